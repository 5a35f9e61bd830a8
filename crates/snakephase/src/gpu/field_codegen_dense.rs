//! Straight-line WGSL for the per-point solve of small robots (m ≤
//! [`DENSE_MAX_LINKS`]): the row-normalised m×m partial-pivot LU of the
//! dense reference solve (`Snake::connection_dense`), every matrix entry a
//! named scalar, pivoting as a compare-and-swap sweep, the same order of
//! operations as `model::kinematics::Lu`. At these sizes the dense code is
//! about as long as the chained one (`super::field_codegen`) and compiles in
//! under a second, and it keeps the singularity mask of the row-normalised
//! LU pivots exactly.

use std::fmt::Write as _;

use super::field_codegen::{link_geometry, partial_pivot_lu, stores, substitute, Output};

/// Largest robot whose field pass uses the dense LU code.
pub(crate) const DENSE_MAX_LINKS: usize = 8;

/// The row-normalised constraint system of eq 3: rows e{k}_{c} of M (the
/// three body columns, then the passive joints), right-hand sides r0/r1
/// for the commanded joints, and their normalised copies a{k}_{c}, b0/b1_{k}.
/// Returns which entries of M are structurally nonzero.
fn constraint_system(
    s: &mut String,
    m: usize,
    ci: usize,
    cj: usize,
    passive: &[usize],
) -> Vec<Vec<bool>> {
    let w = |s: &mut String, line: String| {
        s.push_str("    ");
        s.push_str(&line);
        s.push('\n');
    };
    // ω_b[k, l] as an expression, None where structurally zero (l ≥ k).
    let omega_b = |k: usize, l: usize| -> Option<String> {
        (l < k).then(|| format!("(dmul(ux{k}, px{k} - qx{l}) + dmul(uy{k}, py{k} - qy{l}))"))
    };
    let mut nonzero = vec![vec![false; m]; m];
    for k in 0..m {
        w(s, format!("let e{k}_0 = -uy{k};"));
        w(s, format!("let e{k}_1 = ux{k};"));
        w(
            s,
            format!("let e{k}_2 = dmul(ux{k}, px{k}) + dmul(uy{k}, py{k});"),
        );
        nonzero[k][0] = true;
        nonzero[k][1] = true;
        nonzero[k][2] = true;
        for (q, &l) in passive.iter().enumerate() {
            if let Some(e) = omega_b(k, l) {
                w(s, format!("let e{k}_{} = {e};", q + 3));
                nonzero[k][q + 3] = true;
            }
        }
        for (r, l) in [(0, ci), (1, cj)] {
            match omega_b(k, l) {
                Some(e) => w(s, format!("let r{r}_{k} = -{e};")),
                None => w(s, format!("let r{r}_{k} = dual(0.0, 0.0, 0.0);")),
            }
        }
        let sum = (0..m)
            .filter(|&c| nonzero[k][c])
            .map(|c| format!("e{k}_{c}.x * e{k}_{c}.x"))
            .collect::<Vec<_>>()
            .join(" + ");
        w(s, format!("let s{k} = 1.0 / sqrt({sum});"));
        for c in 0..m {
            if nonzero[k][c] {
                w(s, format!("var a{k}_{c}: real = e{k}_{c}.x * s{k};"));
            } else {
                w(s, format!("var a{k}_{c}: real = 0.0;"));
            }
        }
        w(s, format!("var b0_{k}: real = r0_{k}.x * s{k};"));
        w(s, format!("var b1_{k}: real = r1_{k}.x * s{k};"));
    }
    nonzero
}

/// `fn eval_store(local: u32, ai: real, aj: real)` for an m-link robot
/// with 0-based commanded joints `ci`, `cj`: the solve once, then every
/// output of `outs` stored (`super::field_codegen::stores`).
#[must_use]
pub(crate) fn eval_store(m: usize, ci: usize, cj: usize, outs: &[Output]) -> String {
    let mut s = String::with_capacity(64 * m * m * m);
    let passive: Vec<usize> = (0..m - 1).filter(|&l| l != ci && l != cj).collect();
    s.push_str("fn eval_store(local: u32, ai: real, aj: real) {\n");
    link_geometry(&mut s, m, ci, cj);
    let nonzero = constraint_system(&mut s, m, ci, cj, &passive);
    let curl = outs
        .iter()
        .any(|o| matches!(o, Output::Curl(_) | Output::Total(_)));
    let solve = outs.iter().any(|&o| o != Output::Det);
    partial_pivot_lu(&mut s, m, curl);
    if solve {
        substitute(&mut s, "b0_", m);
        substitute(&mut s, "b1_", m);
    }
    if curl {
        curl_solve(&mut s, m, &nonzero);
        substitute(&mut s, "w", m);
    }
    let values = |o: Output| -> Vec<String> {
        match o {
            Output::Det => vec!["det".into()],
            Output::Row(row) => vec![format!("b0_{row}"), format!("b1_{row}")],
            // [X₁, X₂] in the order of operations of `se2_bracket`.
            Output::Total(0) => vec!["w0 + (b1_2 * b0_1 - b0_2 * b1_1)".into()],
            Output::Total(1) => vec!["w1 + (b0_2 * b1_0 - b1_2 * b0_0)".into()],
            Output::Curl(row) | Output::Total(row) => vec![format!("w{row}")],
        }
    };
    stores(&mut s, outs, &values);
    s.push_str("}\n");
    s
}

/// The right-hand side of the curl solve, w{k} = S[(∂_i rhs₂ − ∂_i M · X₂)
/// − (∂_j rhs₁ − ∂_j M · X₁)] (as `Solved::curl` on the CPU), permuted by
/// the recorded row swaps sw{col}_{r} of the LU.
fn curl_solve(s: &mut String, m: usize, nonzero: &[Vec<bool>]) {
    let w = |s: &mut String, line: String| {
        s.push_str("    ");
        s.push_str(&line);
        s.push('\n');
    };
    for k in 0..m {
        let mut s1 = format!("r1_{k}.y");
        let mut s0 = format!("r0_{k}.z");
        for c in 0..m {
            if nonzero[k][c] {
                let _ = write!(s1, " - e{k}_{c}.y * b1_{c}");
                let _ = write!(s0, " - e{k}_{c}.z * b0_{c}");
            }
        }
        w(s, format!("var w{k}: real = (({s1}) - ({s0})) * s{k};"));
    }
    for col in 0..m {
        for r in col + 1..m {
            w(
                s,
                format!("if (sw{col}_{r}) {{ let t = w{col}; w{col} = w{r}; w{r} = t; }}"),
            );
        }
    }
}
