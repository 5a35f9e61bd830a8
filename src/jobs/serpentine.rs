//! The serpentine supplement's tables: δ_opt(N) against its approximations
//! (eqs 2–4), the PD joint response, the linkage fit and the friction-snake
//! sweep, each one CSV through [`snakephase::export::Table`].

use snakephase::export::Table;
use snakephase::serpentine::delta_opt::DeltaRow;
use snakephase::serpentine::friction::{FrictionOptimum, SweepGrid};
use snakephase::serpentine::linkage::{self, LinkageFit, Sinusoid};
use snakephase::serpentine::pd::PdJoint;

/// The δ table: exact δ_opt(N), the Taylor and asymptotic forms (rad) and
/// their relative errors.
#[must_use]
pub(crate) fn delta_csv(rows: &[DeltaRow]) -> String {
    let mut t = Table::new(&[
        "N",
        "delta_exact",
        "delta_taylor2",
        "delta_taylor4",
        "delta_asym",
        "err_taylor2",
        "err_taylor4",
        "err_asym",
    ]);
    for r in rows {
        let e = r.errors();
        let vals = [
            r.delta_exact,
            r.delta_taylor2,
            r.delta_taylor4,
            r.delta_asym,
            e[0],
            e[1],
            e[2],
        ];
        t.row(std::iter::once(r.links.to_string()).chain(vals.map(|v| v.to_string())));
    }
    t.into_string()
}

/// The PD joint samples: t (s), φ, the closed-form steady state and the
/// reference α sin(ωt + ε) (rad).
#[must_use]
pub(crate) fn pd_csv(joint: &PdJoint, samples: &[[f64; 3]]) -> String {
    let mut t = Table::new(&["t", "phi", "phi_steady", "phi_ref"]);
    for x in samples {
        let r = joint.alpha_rad * (joint.omega_rad_s * x[0] + joint.epsilon_rad).sin();
        t.row([x[0], x[1], joint.steady_phi(x[0]), r]);
    }
    t.into_string()
}

/// The linkage fits: N, link length, total length, area error (absolute and
/// relative) and the supplement's lower bound.
#[must_use]
pub(crate) fn linkage_csv(s: &Sinusoid, fits: &[LinkageFit]) -> String {
    let mut t = Table::new(&[
        "N",
        "link_length",
        "total_length",
        "area_error",
        "relative_error",
        "lower_bound",
    ]);
    for f in fits {
        let vals = [
            f.link_length,
            f.link_length * f.links as f64,
            f.area_error,
            f.relative_error,
            linkage::supplement_lower_bound(s, f.links),
        ];
        t.row(std::iter::once(f.links.to_string()).chain(vals.map(|v| v.to_string())));
    }
    t.into_string()
}

/// Every grid point of the friction sweep: N, δ (rad), forward speed (m/s).
#[must_use]
pub(crate) fn friction_grid_csv(grid: &SweepGrid) -> String {
    let mut t = Table::new(&["N", "delta", "speed"]);
    for (n, d, v) in grid {
        t.row([n.to_string(), d.to_string(), v.to_string()]);
    }
    t.into_string()
}

/// The friction optima: simulated and closed-form δ (rad), their difference,
/// and the speeds (m/s).
#[must_use]
pub(crate) fn friction_optima_csv(optima: &[FrictionOptimum]) -> String {
    let mut t = Table::new(&[
        "N",
        "delta_sim",
        "delta_opt",
        "diff",
        "rel_diff",
        "speed_max",
        "speed_at_delta_opt",
    ]);
    for o in optima {
        let vals = [
            o.delta_sim,
            o.delta_opt,
            o.delta_sim - o.delta_opt,
            (o.delta_sim - o.delta_opt) / o.delta_opt,
            o.speed_max,
            o.speed_at_delta_opt,
        ];
        t.row(std::iter::once(o.links.to_string()).chain(vals.map(|v| v.to_string())));
    }
    t.into_string()
}
