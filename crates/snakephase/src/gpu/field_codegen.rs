//! Straight-line WGSL for the per-point solve of `shaders/field_pass.wgsl`
//! and the stores of its outputs.
//!
//! The field pass emits the whole solve for one (m, commanded pair,
//! component) with every quantity a named scalar: geometry of eq 2 as
//! duals, then the chained O(m) solve of the CPU twin (`model::chain`) in
//! exactly its order of operations: row norms from running second moments,
//! the forward sweep that writes each passive rate as an affine function of
//! the body twist ξ, the row-normalised 3×3 Schur complement factorised by
//! partial pivoting as a compare-and-swap sweep, and, for the curls, the
//! dual residual sweep and a second forward sweep with the same factors.
//! The code grows linearly in m (a dense m×m LU grew like m³, too large to
//! compile in reasonable time on lavapipe at m = 32; BENCHMARKS.md, "The
//! chained O(m) solve"). Up to eight links the dense LU code of
//! `field_codegen_dense` is used instead. Software adapters (lavapipe,
//! llvmpipe) keep private arrays in memory and index them per lane; named
//! scalars stay in registers, which is why the solve is straight-line code
//! rather than loops over private arrays (BENCHMARKS.md, "Field
//! engine"). Hand-written because no crate generates WGSL of this shape.

use std::fmt::Write as _;

/// One value the generated `eval_store` stores per grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Output {
    /// Row `row` of X in both columns.
    Row(usize),
    /// The curl of row `row` of X.
    Curl(usize),
    /// The total Lie bracket of body row `row` (0..3): its curl plus the
    /// se(2) bracket of the two columns of −A.
    Total(usize),
    /// The normalised determinant.
    Det,
}

/// The link geometry of eq 2 in the body frame of link 1 as duals in
/// (α_i, α_j): per link k its direction (ux, uy), start point (px, py),
/// absolute angle phi and joint point (qx, qy); joint l's angle is α_i or
/// α_j when commanded, else its affine slice from `prm`.
pub(crate) fn link_geometry(s: &mut String, m: usize, ci: usize, cj: usize) {
    let w = |s: &mut String, line: String| {
        s.push_str("    ");
        s.push_str(&line);
        s.push('\n');
    };
    w(s, "let half = prm[PRM_LINK_LENGTH] * 0.5;".into());
    w(s, "let ux0 = dual(1.0, 0.0, 0.0);".into());
    w(s, "let uy0 = dual(0.0, 0.0, 0.0);".into());
    w(s, "let px0 = dual(0.0, 0.0, 0.0);".into());
    w(s, "let py0 = dual(0.0, 0.0, 0.0);".into());
    w(s, "let phi0 = dual(0.0, 0.0, 0.0);".into());
    for l in 0..m - 1 {
        let n = l + 1;
        w(s, format!("let qx{l} = px{l} + ux{l} * half;"));
        w(s, format!("let qy{l} = py{l} + uy{l} * half;"));
        let a = if l == ci {
            "dual(ai, 1.0, 0.0)".to_string()
        } else if l == cj {
            "dual(aj, 0.0, 1.0)".to_string()
        } else {
            // The slice coefficients (c0, ci, cj) of joint l.
            let b = super::field_pass::prm::slice(l);
            format!(
                "dual(prm[{b}u] + prm[{}u] * ai + prm[{}u] * aj, 0.0, 0.0)",
                b + 1,
                b + 2
            )
        };
        w(s, format!("let phi{n} = phi{l} + {a};"));
        w(s, format!("let sn{n} = r_sin(phi{n}.x);"));
        w(s, format!("let cs{n} = r_cos(phi{n}.x);"));
        w(
            s,
            format!("let ux{n} = dual(cs{n}, -sn{n} * phi{n}.y, -sn{n} * phi{n}.z);"),
        );
        w(
            s,
            format!("let uy{n} = dual(sn{n}, cs{n} * phi{n}.y, cs{n} * phi{n}.z);"),
        );
        w(s, format!("let px{n} = qx{l} + ux{n} * half;"));
        w(s, format!("let py{n} = qy{l} + uy{n} * half;"));
    }
}

/// Emits one indented line.
fn w(s: &mut String, line: &str) {
    s.push_str("    ");
    s.push_str(line);
    s.push('\n');
}

/// Row norms of M from running second moments (as `chain::row_scales`):
/// per link k the shift hx/hy{k} = p_k − p_{k−1}, for passive joint k−1 the
/// arm ax/ay{k} = p_k − q_{k−1} and pivot piv{k} = u_k · arm, the row's
/// ω_ξ values e{k}_0..2 and its scale sc{k} = 1/‖row k‖.
fn row_scales(s: &mut String, m: usize, passive: &[bool]) {
    w(s, "var txx: real = 0.0;");
    w(s, "var txy: real = 0.0;");
    w(s, "var tyy: real = 0.0;");
    w(s, "var ex: real = 0.0;");
    w(s, "var ey: real = 0.0;");
    w(s, "var cnt: real = 0.0;");
    for k in 0..m {
        if k > 0 {
            let l = k - 1;
            w(s, &format!("let hx{k} = px{k}.x - px{l}.x;"));
            w(s, &format!("let hy{k} = py{k}.x - py{l}.x;"));
            w(s, &format!("let ax{k} = px{k}.x - qx{l}.x;"));
            w(s, &format!("let ay{k} = py{k}.x - qy{l}.x;"));
            w(
                s,
                &format!("txx = txx + (2.0 * hx{k} * ex + cnt * hx{k} * hx{k});"),
            );
            w(
                s,
                &format!("txy = txy + (hx{k} * ey + ex * hy{k} + cnt * hx{k} * hy{k});"),
            );
            w(
                s,
                &format!("tyy = tyy + (2.0 * hy{k} * ey + cnt * hy{k} * hy{k});"),
            );
            w(s, &format!("ex = ex + cnt * hx{k};"));
            w(s, &format!("ey = ey + cnt * hy{k};"));
            if passive[l] {
                w(s, &format!("txx = txx + ax{k} * ax{k};"));
                w(s, &format!("txy = txy + ax{k} * ay{k};"));
                w(s, &format!("tyy = tyy + ay{k} * ay{k};"));
                w(s, &format!("ex = ex + ax{k};"));
                w(s, &format!("ey = ey + ay{k};"));
                w(s, "cnt = cnt + 1.0;");
                w(
                    s,
                    &format!("let piv{k} = ux{k}.x * ax{k} + uy{k}.x * ay{k};"),
                );
            }
        }
        w(s, &format!("let e{k}_0 = -uy{k}.x;"));
        w(s, &format!("let e{k}_1 = ux{k}.x;"));
        w(
            s,
            &format!("let e{k}_2 = ux{k}.x * px{k}.x + uy{k}.x * py{k}.x;"),
        );
        w(
            s,
            &format!(
                "let sc{k} = 1.0 / sqrt(e{k}_0 * e{k}_0 + e{k}_1 * e{k}_1 + e{k}_2 * e{k}_2 \
                 + (ux{k}.x * ux{k}.x * txx + 2.0 * ux{k}.x * uy{k}.x * txy + uy{k}.x * uy{k}.x * tyy));"
            ),
        );
    }
}

/// The forward sweep of `chain::sweep` over the five columns (ξ_x, ξ_y,
/// ξ_θ, commanded column 0, commanded column 1): passive rates y{l}_{n},
/// and the three Schur rows sr{r}_{n}.
fn forward_sweep(s: &mut String, m: usize, ci: usize, cj: usize, passive: &[bool]) {
    for n in 0..5 {
        w(s, &format!("var dx{n}: real = 0.0;"));
        w(s, &format!("var dy{n}: real = 0.0;"));
        w(s, &format!("var ys{n}: real = 0.0;"));
    }
    let inj = |k: usize, n: usize| -> Option<String> { (n < 3).then(|| format!("e{k}_{n}")) };
    for n in 0..5 {
        let v = inj(0, n).unwrap_or_else(|| "0.0".into());
        w(s, &format!("let sr0_{n}: real = {v};"));
    }
    let mut next = 1;
    for k in 1..m {
        let l = k - 1;
        for n in 0..5 {
            w(s, &format!("dx{n} = dx{n} + hx{k} * ys{n};"));
            w(s, &format!("dy{n} = dy{n} + hy{k} * ys{n};"));
        }
        let sum = |n: usize| match inj(k, n) {
            Some(e) => format!("{e} + ux{k}.x * dx{n} + uy{k}.x * dy{n}"),
            None => format!("ux{k}.x * dx{n} + uy{k}.x * dy{n}"),
        };
        if passive[l] {
            for n in 0..5 {
                w(s, &format!("let y{l}_{n} = -({}) / piv{k};", sum(n)));
                w(s, &format!("dx{n} = dx{n} + ax{k} * y{l}_{n};"));
                w(s, &format!("dy{n} = dy{n} + ay{k} * y{l}_{n};"));
                w(s, &format!("ys{n} = ys{n} + y{l}_{n};"));
            }
        } else {
            // A commanded joint: rate 1 in its own column, 0 elsewhere.
            let n = if l == ci { 3 } else { 4 };
            debug_assert!(l == ci || l == cj);
            w(s, &format!("dx{n} = dx{n} + ax{k};"));
            w(s, &format!("dy{n} = dy{n} + ay{k};"));
            w(s, &format!("ys{n} = ys{n} + 1.0;"));
            for n in 0..5 {
                w(s, &format!("let sr{next}_{n} = {};", sum(n)));
            }
            next += 1;
        }
    }
}

/// Normalises the Schur rows (links `rows`) into a{r}_{c} with right-hand
/// sides b0_{r}, b1_{r}, then the 3×3 partial-pivot LU as in `Lu::new`
/// (recording swaps in sw{col}_{r} when `record`), det and minp including
/// the passive pivots, and the row-permutation sign.
fn schur_lu(s: &mut String, m: usize, rows: [usize; 3], passive: &[bool], record: bool) {
    for (r, k) in rows.iter().enumerate() {
        for c in 0..3 {
            w(s, &format!("var a{r}_{c}: real = sr{r}_{c} * sc{k};"));
        }
        w(s, &format!("var b0_{r}: real = -sr{r}_3 * sc{k};"));
        w(s, &format!("var b1_{r}: real = -sr{r}_4 * sc{k};"));
    }
    partial_pivot_lu(s, 3, record);
    for k in 1..m {
        if passive[k - 1] {
            w(s, &format!("let pk{k} = piv{k} * sc{k};"));
            w(s, &format!("det = det * pk{k};"));
            w(s, &format!("minp = min(minp, abs(pk{k}));"));
        }
    }
    if (rows[1] + rows[2]).is_multiple_of(2) {
        // Sign of moving rows lo + 1 and hi + 1 to positions 1 and 2.
        w(s, "det = -det;");
    }
}

/// The n×n partial-pivot LU in place on a{r}_{c} with right-hand sides
/// b0_{r}, b1_{r}, in the order of operations of `Lu::new`: row swaps
/// recorded in sw{col}_{r} when `record`, `det` the product of the pivots
/// with the swaps' sign, `minp` the smallest |pivot|; a zero pivot skips
/// its elimination, as the CPU twin does. Shared by the dense m×m solve
/// and the chained solve's 3×3 Schur complement.
pub(super) fn partial_pivot_lu(s: &mut String, n: usize, record: bool) {
    w(s, "var det: real = 1.0;");
    w(s, "var minp: real = 0.0;");
    for col in 0..n {
        for r in col + 1..n {
            if record {
                w(s, &format!("var sw{col}_{r} = false;"));
            }
            let mut body = String::new();
            for c in 0..n {
                let _ = write!(
                    body,
                    "let t{c} = a{col}_{c}; a{col}_{c} = a{r}_{c}; a{r}_{c} = t{c}; "
                );
            }
            let _ = write!(
                body,
                "let u0 = b0_{col}; b0_{col} = b0_{r}; b0_{r} = u0; let u1 = b1_{col}; b1_{col} = b1_{r}; b1_{r} = u1; det = -det;"
            );
            if record {
                let _ = write!(body, " sw{col}_{r} = true;");
            }
            w(
                s,
                &format!("if (abs(a{r}_{col}) > abs(a{col}_{col})) {{ {body} }}"),
            );
        }
        w(s, &format!("let d{col} = a{col}_{col};"));
        w(s, &format!("det = det * d{col};"));
        if col == 0 {
            w(s, "minp = abs(d0);");
        } else {
            w(s, &format!("minp = min(minp, abs(d{col}));"));
        }
        // A zero pivot skips its elimination, as the CPU twin does: the
        // point is singular, and dividing by it would turn det into NaN.
        if col + 1 < n {
            w(s, &format!("if (d{col} != 0.0) {{"));
            for r in col + 1..n {
                // The multiplier lives where the eliminated entry was (as
                // in the CPU's in-place LU), so later row swaps carry it.
                w(s, &format!("a{r}_{col} = a{r}_{col} / d{col};"));
                for c in col + 1..n {
                    w(
                        s,
                        &format!("a{r}_{c} = a{r}_{c} - a{r}_{col} * a{col}_{c};"),
                    );
                }
            }
            w(s, "}");
        }
    }
}

/// Forward then back substitution of the n×n LU of [`partial_pivot_lu`]
/// on `{v}{0..n}` (as `Lu::solve`).
pub(super) fn substitute(s: &mut String, v: &str, n: usize) {
    for r in 0..n {
        for c in 0..r {
            w(s, &format!("{v}{r} = {v}{r} - a{r}_{c} * {v}{c};"));
        }
    }
    for r in (0..n).rev() {
        for c in r + 1..n {
            w(s, &format!("{v}{r} = {v}{r} - a{r}_{c} * {v}{c};"));
        }
        w(s, &format!("{v}{r} = {v}{r} / a{r}_{r};"));
    }
}

/// Joint l's rate in a solution: ξ in `{xi}0..2`, g from columns 0..3 of
/// the forward sweep, f from `f` (`chain::Chain::finish`).
fn rate(l: usize, xi: &str, f: &str) -> String {
    format!("(y{l}_0 * {xi}0 + y{l}_1 * {xi}1 + y{l}_2 * {xi}2 + {f})")
}

impl Output {
    /// Values per grid point: 2 for a row of X (both columns), else 1.
    #[must_use]
    pub(crate) fn channels(self) -> usize {
        match self {
            Self::Row(_) => 2,
            _ => 1,
        }
    }

    /// Whether this output needs the solve (everything but the
    /// determinant).
    fn solves(self) -> bool {
        self != Self::Det
    }

    /// Whether this output needs the curl solve.
    fn curls(self) -> bool {
        matches!(self, Self::Curl(_) | Self::Total(_))
    }
}

/// Emits the stores of every output (`store_one` / `store_two` of
/// `shaders/field_pass.wgsl`): output k's values at channel offset
/// `base` (the channels of the outputs before it), masked where the
/// smallest pivot is below the tolerance (not for the determinant) or a
/// value is not finite. `values(o)` gives the expressions of output o.
pub(crate) fn stores(s: &mut String, outs: &[Output], values: &dyn Fn(Output) -> Vec<String>) {
    w(s, "let regular = minp >= prm[PRM_SINGULAR_TOL];");
    let mut base = 0;
    for (k, &o) in outs.iter().enumerate() {
        let regular = if o == Output::Det { "true" } else { "regular" };
        let v = values(o);
        match v.as_slice() {
            [a, b] => w(
                s,
                &format!("store_two({k}u, {base}u, local, {a}, {b}, {regular});"),
            ),
            [a] => w(
                s,
                &format!("store_one({k}u, {base}u, local, {a}, {regular});"),
            ),
            _ => unreachable!("one or two values per output"),
        }
        base += o.channels();
    }
}

/// `fn eval_store(local: u32, ai: real, aj: real)` for one output
/// ([`eval_store`] of `[out]`).
#[must_use]
#[cfg(test)]
pub(crate) fn eval_point(m: usize, ci: usize, cj: usize, out: Output) -> String {
    eval_store(m, ci, cj, &[out])
}

/// `fn eval_store(local: u32, ai: real, aj: real)`: the solve at (α_i, α_j)
/// done once for an m-link robot with 0-based commanded joints `ci`, `cj`,
/// then every output of `outs` stored for tile point `local` (`stores`):
/// the dense LU code up to eight links (where it is as short, and its
/// pivots are the singularity mask the figures were drawn with), the
/// chained solve above.
#[must_use]
pub(crate) fn eval_store(m: usize, ci: usize, cj: usize, outs: &[Output]) -> String {
    if m <= super::field_codegen_dense::DENSE_MAX_LINKS {
        return super::field_codegen_dense::eval_store(m, ci, cj, outs);
    }
    let mut s = String::with_capacity(4096 * m);
    let passive: Vec<bool> = (0..m - 1).map(|l| l != ci && l != cj).collect();
    let order: Vec<usize> = (0..m - 1).filter(|&l| passive[l]).collect();
    let rows = [0, ci.min(cj) + 1, ci.max(cj) + 1];
    let solve = outs.iter().any(|o| o.solves());
    let curl = outs.iter().any(|o| o.curls());
    s.push_str("fn eval_store(local: u32, ai: real, aj: real) {\n");
    link_geometry(&mut s, m, ci, cj);
    row_scales(&mut s, m, &passive);
    forward_sweep(&mut s, m, ci, cj, &passive);
    schur_lu(&mut s, m, rows, &passive, curl);
    if solve {
        substitute(&mut s, "b0_", 3);
        substitute(&mut s, "b1_", 3);
    }
    if curl {
        residual_sweep(&mut s, m, ci, &passive);
        curl_sweep(&mut s, m, rows, &passive);
    }
    // Row r of a solution: ξ for r < 3, else passive joint r − 3.
    let pick = |r: usize, xi: &str, f: &dyn Fn(usize) -> String| -> String {
        if r < 3 {
            format!("{xi}{r}")
        } else {
            let l = order[r - 3];
            rate(l, xi, &f(l))
        }
    };
    let values = |o: Output| -> Vec<String> {
        match o {
            Output::Det => vec!["det".into()],
            Output::Row(row) => vec![
                pick(row, "b0_", &|l| format!("y{l}_3")),
                pick(row, "b1_", &|l| format!("y{l}_4")),
            ],
            Output::Curl(row) | Output::Total(row) => {
                let v = pick(row, "z", &|l| format!("f{l}"));
                vec![match o {
                    // [X₁, X₂] in the order of operations of `se2_bracket`.
                    Output::Total(0) => format!("{v} + (b1_2 * b0_1 - b0_2 * b1_1)"),
                    Output::Total(1) => format!("{v} + (b0_2 * b1_0 - b1_2 * b0_0)"),
                    _ => v,
                }]
            }
        }
    };
    stores(&mut s, outs, &values);
    s.push_str("}\n");
    s
}

/// The curl right-hand side w{k} = ∂_j ρ⁽⁰⁾_k − ∂_i ρ⁽¹⁾_k from the dual
/// residuals ρ_k = ω_ξ[k] · ξ + Σ_{l<k} ω_b[k, l] y_l of both solved
/// columns (as `chain::residuals`).
fn residual_sweep(s: &mut String, m: usize, ci: usize, passive: &[bool]) {
    for c in 0..2 {
        w(s, &format!("var rdx{c} = dual(0.0, 0.0, 0.0);"));
        w(s, &format!("var rdy{c} = dual(0.0, 0.0, 0.0);"));
        w(s, &format!("var rys{c}: real = 0.0;"));
    }
    for k in 0..m {
        if k > 0 {
            let l = k - 1;
            for c in 0..2 {
                let y = if passive[l] {
                    Some(rate(l, &format!("b{c}_"), &format!("y{l}_{}", 3 + c)))
                } else if (l == ci) == (c == 0) {
                    None // rate 1
                } else {
                    Some("0.0".to_string())
                };
                let y = y.unwrap_or_else(|| "1.0".into());
                w(s, &format!("let ry{c}_{l}: real = {y};"));
                for (d, p, q) in [("rdx", "px", "qx"), ("rdy", "py", "qy")] {
                    w(
                        s,
                        &format!(
                            "{d}{c} = {d}{c} + ({p}{k} - {p}{l}) * rys{c} + ({p}{k} - {q}{l}) * ry{c}_{l};"
                        ),
                    );
                }
                w(s, &format!("rys{c} = rys{c} + ry{c}_{l};"));
            }
        }
        w(
            s,
            &format!("let re{k} = dmul(ux{k}, px{k}) + dmul(uy{k}, py{k});"),
        );
        for c in 0..2 {
            w(
                s,
                &format!(
                    "let rho{c}_{k} = -uy{k} * b{c}_0 + ux{k} * b{c}_1 + re{k} * b{c}_2 + dmul(ux{k}, rdx{c}) + dmul(uy{k}, rdy{c});"
                ),
            );
        }
        w(s, &format!("let w{k} = rho0_{k}.z - rho1_{k}.y;"));
    }
}

/// The second forward sweep (one column, right-hand side w, commanded rates
/// zero) with the factors of the first: constants f{l}, the Schur right-hand
/// side z0..2 permuted by the recorded swaps, and its substitution.
fn curl_sweep(s: &mut String, m: usize, rows: [usize; 3], passive: &[bool]) {
    w(s, "var zdx: real = 0.0;");
    w(s, "var zdy: real = 0.0;");
    w(s, "var zys: real = 0.0;");
    w(s, "let zr0 = -w0;");
    let mut next = 1;
    for k in 1..m {
        let l = k - 1;
        w(s, &format!("zdx = zdx + hx{k} * zys;"));
        w(s, &format!("zdy = zdy + hy{k} * zys;"));
        let sum = format!("-w{k} + ux{k}.x * zdx + uy{k}.x * zdy");
        if passive[l] {
            w(s, &format!("let f{l} = -({sum}) / piv{k};"));
            w(s, &format!("zdx = zdx + ax{k} * f{l};"));
            w(s, &format!("zdy = zdy + ay{k} * f{l};"));
            w(s, &format!("zys = zys + f{l};"));
        } else {
            w(s, &format!("let zr{next} = {sum};"));
            next += 1;
        }
    }
    for (r, k) in rows.iter().enumerate() {
        w(s, &format!("var z{r}: real = -zr{r} * sc{k};"));
    }
    for col in 0..3 {
        for r in col + 1..3 {
            w(
                s,
                &format!("if (sw{col}_{r}) {{ let t = z{col}; z{col} = z{r}; z{r} = t; }}"),
            );
        }
    }
    substitute(s, "z", 3);
}
