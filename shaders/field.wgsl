// Field pass: one invocation per grid point. GPU twin of
// `src/model/kinematics.rs` + `src/field/cpu.rs`: builds the constraint
// system of eq 3 with dual numbers in the two commanded angles, solves it by
// the same row-normalised partial-pivot LU, and writes one component.
//
// `real` (f32 or f64), r_sin/r_cos/r_atan and `const M: u32` (the number of
// links) come from the prelude that `src/gpu/field_pass.rs` puts in front of
// this file. One pipeline per M: constant loop bounds and arrays sized for
// the robot let the compiler unroll and keep the small systems in registers.

// Component codes (mirror `gpu::field_pass::ComponentCode`).
const C_A: u32 = 0u;    // two columns of row `row` of X (−A or J)
const C_CURL: u32 = 1u; // curl of row `row` of X
const C_DET: u32 = 2u;  // row-normalised determinant

struct Params {
    links: u32,       // == M (kept for layout and checks)
    ci: u32,          // 0-based commanded joints
    cj: u32,
    code: u32,
    row: u32,         // row of X: 0..3 body rows, 3 + p for passive p
    nx: u32,
    offset: u32,      // first point of this tile (row-major index)
    count: u32,       // points in this tile
    use_arctan: u32,
    row_stride: u32,  // invocations per dispatch row (workgroups_x * 64)
    _pad0: u32,
    _pad1: u32,
};

@group(0) @binding(0) var<uniform> u: Params;
// [R, x_lo, x_step, y_lo, y_step, arctan_k, singular_tol, 0, then per joint l: c0, ci, cj]
@group(0) @binding(1) var<storage, read> prm: array<real>;
@group(0) @binding(2) var<storage, read_write> out_vals: array<real>;
@group(0) @binding(3) var<storage, read_write> out_valid: array<u32>;

// Dual number (value, ∂/∂α_i, ∂/∂α_j).
alias dual = vec3<real>;

fn dmul(a: dual, b: dual) -> dual {
    return dual(a.x * b.x, a.y * b.x + a.x * b.y, a.z * b.x + a.x * b.z);
}

var<private> dir_x: array<dual, M>;
var<private> dir_y: array<dual, M>;
var<private> cen_x: array<dual, M>;
var<private> cen_y: array<dual, M>;
var<private> jnt_x: array<dual, M>;
var<private> jnt_y: array<dual, M>;
var<private> mat: array<real, M * M>;
var<private> perm: array<u32, M>;
var<private> scale: array<real, M>;
var<private> x0: array<real, M>;
var<private> x1: array<real, M>;
var<private> w0: array<real, M>;

fn omega_xi(k: u32, col: u32) -> dual {
    if (col == 0u) { return -dir_y[k]; }
    if (col == 1u) { return dir_x[k]; }
    return dmul(dir_x[k], cen_x[k]) + dmul(dir_y[k], cen_y[k]);
}

fn omega_b(k: u32, l: u32) -> dual {
    if (l >= k) { return dual(0.0, 0.0, 0.0); }
    return dmul(dir_x[k], cen_x[k] - jnt_x[l]) + dmul(dir_y[k], cen_y[k] - jnt_y[l]);
}

// The q-th passive joint: joints in ascending order, skipping ci and cj.
fn passive_joint(q: u32) -> u32 {
    let lo = min(u.ci, u.cj);
    let hi = max(u.ci, u.cj);
    var l = q;
    if (l >= lo) { l = l + 1u; }
    if (l >= hi) { l = l + 1u; }
    return l;
}

fn entry(k: u32, col: u32) -> dual {
    if (col < 3u) { return omega_xi(k, col); }
    return omega_b(k, passive_joint(col - 3u));
}

fn build_geometry(ai: real, aj: real) {
    let half = prm[0] * 0.5;
    let m = M;
    var phi = dual(0.0, 0.0, 0.0);
    var px = dual(0.0, 0.0, 0.0);
    var py = dual(0.0, 0.0, 0.0);
    var ux = dual(1.0, 0.0, 0.0);
    var uy = dual(0.0, 0.0, 0.0);
    dir_x[0] = ux;
    dir_y[0] = uy;
    cen_x[0] = px;
    cen_y[0] = py;
    for (var l = 0u; l < m - 1u; l = l + 1u) {
        let qx = px + ux * half;
        let qy = py + uy * half;
        jnt_x[l] = qx;
        jnt_y[l] = qy;
        var a: dual;
        if (l == u.ci) {
            a = dual(ai, 1.0, 0.0);
        } else if (l == u.cj) {
            a = dual(aj, 0.0, 1.0);
        } else {
            let b = 8u + 3u * l;
            a = dual(prm[b] + prm[b + 1u] * ai + prm[b + 2u] * aj, 0.0, 0.0);
        }
        phi = phi + a;
        let s = r_sin(phi.x);
        let c = r_cos(phi.x);
        ux = dual(c, -s * phi.y, -s * phi.z);
        uy = dual(s, c * phi.y, c * phi.z);
        px = qx + ux * half;
        py = qy + uy * half;
        dir_x[l + 1u] = ux;
        dir_y[l + 1u] = uy;
        cen_x[l + 1u] = px;
        cen_y[l + 1u] = py;
    }
}

var<private> min_pivot: real;

// Row-normalised system and its LU; returns the determinant and leaves the
// smallest |pivot| in `min_pivot` (the singularity test, as on the CPU).
fn factorise() -> real {
    let m = M;
    for (var k = 0u; k < m; k = k + 1u) {
        var n2: real = 0.0;
        for (var c = 0u; c < m; c = c + 1u) {
            let e = entry(k, c).x;
            n2 = n2 + e * e;
        }
        var s: real = 0.0;
        if (n2 > 0.0) { s = 1.0 / sqrt(n2); }
        scale[k] = s;
        for (var c = 0u; c < m; c = c + 1u) {
            mat[k * m + c] = entry(k, c).x * s;
        }
        x0[k] = -omega_b(k, u.ci).x * s;
        x1[k] = -omega_b(k, u.cj).x * s;
        perm[k] = k;
    }
    // Partial pivoting as a compare-and-swap sweep: after the sweep over
    // rows r > col, row col holds the largest |entry| of the column (the
    // pivot partial pivoting picks). Every index is a loop counter, so the
    // compiler can unroll and keep the matrix in registers.
    var det: real = 1.0;
    for (var col = 0u; col < m; col = col + 1u) {
        for (var r = col + 1u; r < m; r = r + 1u) {
            if (abs(mat[r * m + col]) > abs(mat[col * m + col])) {
                for (var c = 0u; c < m; c = c + 1u) {
                    let t = mat[col * m + c];
                    mat[col * m + c] = mat[r * m + c];
                    mat[r * m + c] = t;
                }
                let tp = perm[col];
                perm[col] = perm[r];
                perm[r] = tp;
                det = -det;
            }
        }
        let d = mat[col * m + col];
        det = det * d;
        if (col == 0u || abs(d) < min_pivot) { min_pivot = abs(d); }
        if (d == 0.0) { continue; }
        for (var r = col + 1u; r < m; r = r + 1u) {
            let f = mat[r * m + col] / d;
            mat[r * m + col] = f;
            for (var c = col + 1u; c < m; c = c + 1u) {
                mat[r * m + c] = mat[r * m + c] - f * mat[col * m + c];
            }
        }
    }
    return det;
}

// Solves in place: `which` selects x0, x1 or w0 as the right-hand side.
fn lu_solve(which: u32) {
    let m = M;
    var b: array<real, M>;
    for (var k = 0u; k < m; k = k + 1u) {
        let p = perm[k];
        if (which == 0u) { b[k] = x0[p]; }
        else if (which == 1u) { b[k] = x1[p]; }
        else { b[k] = w0[p]; }
    }
    for (var r = 0u; r < m; r = r + 1u) {
        var s = b[r];
        for (var c = 0u; c < r; c = c + 1u) { s = s - mat[r * m + c] * b[c]; }
        b[r] = s;
    }
    for (var rr = 0u; rr < m; rr = rr + 1u) {
        let r = m - 1u - rr;
        var s = b[r];
        for (var c = r + 1u; c < m; c = c + 1u) { s = s - mat[r * m + c] * b[c]; }
        b[r] = s / mat[r * m + r];
    }
    for (var k = 0u; k < m; k = k + 1u) {
        if (which == 0u) { x0[k] = b[k]; }
        else if (which == 1u) { x1[k] = b[k]; }
        else { w0[k] = b[k]; }
    }
}

fn is_finite(v: real) -> bool {
    // NaN fails the comparison; ±inf is not below the largest finite value.
    return abs(v) <= prm[7];
}

fn display(v: real) -> real {
    if (u.use_arctan == 1u) {
        let k = prm[5];
        return r_atan(k * v) / k;
    }
    return v;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = gid.x + gid.y * u.row_stride;
    if (local >= u.count) { return; }
    let idx = u.offset + local;
    let ix = idx % u.nx;
    let iy = idx / u.nx;
    let ai = prm[1] + real(ix) * prm[2];
    let aj = prm[3] + real(iy) * prm[4];
    build_geometry(ai, aj);
    let det = factorise();
    let m = M;

    if (u.code == C_DET) {
        out_vals[local] = display(det);
        out_valid[local] = select(0u, 1u, is_finite(det));
        return;
    }
    let two = u.code == C_A;
    if (!(min_pivot >= prm[6])) {
        out_vals[local * select(1u, 2u, two)] = 0.0;
        if (two) { out_vals[local * 2u + 1u] = 0.0; }
        out_valid[local] = 0u;
        return;
    }
    lu_solve(0u);
    lu_solve(1u);
    if (two) {
        let a = display(x0[u.row]);
        let b = display(x1[u.row]);
        let ok = is_finite(a) && is_finite(b);
        out_vals[local * 2u] = select(0.0, a, ok);
        out_vals[local * 2u + 1u] = select(0.0, b, ok);
        out_valid[local] = select(0u, 1u, ok);
        return;
    }
    // ∂_i of column 2 minus ∂_j of column 1 in one solve (as the CPU twin):
    // w = S[(∂_i rhs₂ − ∂_i M · X₂) − (∂_j rhs₁ − ∂_j M · X₁)].
    for (var k = 0u; k < m; k = k + 1u) {
        var s1 = -omega_b(k, u.cj).y;
        var s0 = -omega_b(k, u.ci).z;
        for (var c = 0u; c < m; c = c + 1u) {
            let e = entry(k, c);
            s1 = s1 - e.y * x1[c];
            s0 = s0 - e.z * x0[c];
        }
        w0[k] = (s1 - s0) * scale[k];
    }
    lu_solve(2u);
    let v = display(w0[u.row]);
    let ok = is_finite(v);
    out_vals[local] = select(0.0, v, ok);
    out_valid[local] = select(0u, 1u, ok);
}
