//! The PD-driven joint of the supplement's Sec. II against RK4 integration
//! of its ODE, and the `serpentine pd` command.

use std::process::Command;

use snakephase::serpentine::pd::*;

use crate::common::cli::{assert_rejected, run_ok};

const EXE: &str = env!("CARGO_BIN_EXE_snakephase");

/// A 0.2 kg, 0.1 m link (I = 1.667e-4 kg m²), k_p = 1: k_d = 0.005 is
/// underdamped (c² < 4bI), k_d = 0.1 overdamped.
fn joint(kd: f64, epsilon: f64) -> PdJoint {
    PdJoint::new(0.2, 0.1, 1.0, kd, 0.5, 10.0, epsilon).unwrap()
}

/// RK4 from rest, fitted over the last 3 drive periods once the transient
/// is below e^{-14} of its size: amplitude and phase agree with the closed
/// form to 1e-6 (the leftover transient is ~1e-6·α; RK4 error ~1e-12).
#[test]
fn steady_state_matches_integration() {
    for (kd, eps) in [(0.005, 0.0), (0.1, 0.0), (0.005, 0.7), (0.02, -1.1)] {
        let j = joint(kd, eps);
        let period = std::f64::consts::TAU / j.omega_rad_s;
        let settle = 14.0 / j.decay_rate();
        let samples = j.simulate(settle + 3.0 * period, j.default_dt_secs());
        let (fs, fc) = fit_sinusoid(&samples, j.omega_rad_s, settle);
        let ss = j.steady_state();
        assert!(
            (fs - ss.sin_coeff).abs() < 1e-6,
            "kd={kd}: {fs} vs {}",
            ss.sin_coeff
        );
        assert!(
            (fc - ss.cos_coeff).abs() < 1e-6,
            "kd={kd}: {fc} vs {}",
            ss.cos_coeff
        );
        assert!((fs.hypot(fc) - ss.amplitude_rad).abs() < 1e-6);
    }
}

/// The supplement's steady-state term equals the cos(ωt) coefficient of the
/// closed form for ε = 0, to rounding, and the sin(ωt) (in-phase) part that
/// the supplement leaves out is the larger one at these gains.
#[test]
fn supplement_term_is_the_quadrature_part() {
    for kd in [0.001, 0.005, 0.05, 0.5] {
        let j = joint(kd, 0.0);
        let ss = j.steady_state();
        let sup = j.supplement_cos_coefficient();
        assert!(
            (sup - ss.cos_coeff).abs() < 1e-14 * ss.amplitude_rad,
            "kd={kd}"
        );
        assert!(ss.sin_coeff.abs() > ss.cos_coeff.abs(), "kd={kd}");
    }
}

/// Underdamped: the supplement's exponentials both decay at c/(2I) (the
/// first has a complex root whose real part is 0), and the simulated
/// transient decays at that rate to 1e-4 relative.
#[test]
fn underdamped_transient_decays_as_the_supplement_says() {
    let j = joint(0.005, 0.0);
    assert_eq!(j.damping(), Damping::Under);
    let sup = j.supplement_decay_rates();
    let want = j.kd / (2.0 * j.inertia());
    assert!((sup[0] - want).abs() < 1e-12 * want && (sup[1] - want).abs() < 1e-12 * want);
    let samples = j.simulate(10.0 / want, j.default_dt_secs());
    let got = measured_decay_rate(&j, &samples, 1e-9).unwrap();
    assert!(
        (got - want).abs() < 1e-4 * want,
        "measured {got}, want {want}"
    );
}

/// Overdamped: the transient decays at the slow eigenvalue
/// (c − √(c² − 4bI))/(2I) ≈ 10.17 1/s, not at the supplement's c/(2I) =
/// 300 1/s nor (c + √(c² − 4bI))/(2I) ≈ 590 1/s; the supplement's second
/// exponent should read e^{−(c − √(c²−4bI))t/(2I)}.
#[test]
fn overdamped_transient_decays_at_the_slow_eigenvalue() {
    let j = joint(0.1, 0.0);
    assert_eq!(j.damping(), Damping::Over);
    let (i, b, c) = (j.inertia(), j.kp, j.kd);
    let slow = (c - (c * c - 4.0 * b * i).sqrt()) / (2.0 * i);
    assert!((j.decay_rate() - slow).abs() < 1e-9 * slow);
    let samples = j.simulate(12.0 / slow, j.default_dt_secs());
    let got = measured_decay_rate(&j, &samples, 1e-9).unwrap();
    assert!(
        (got - slow).abs() < 1e-4 * slow,
        "measured {got}, want {slow}"
    );
    let sup = j.supplement_decay_rates();
    assert!(sup.iter().all(|&r| r > 20.0 * got), "{sup:?} vs {got}");
}

#[test]
fn cli_prints_and_writes_csv() {
    let dir = std::env::temp_dir().join(format!("snakephase-pd-{}", std::process::id()));
    let csv = dir.join("pd.csv");
    let out = run_ok(
        Command::new(EXE)
            .args(["serpentine", "pd", "--duration", "0.2", "--csv"])
            .arg(&csv),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("Underdamped"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("t,phi,phi_steady,phi_ref\n"));
    assert!(text.lines().count() > 100);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_rejects_non_positive_gains() {
    let dir = std::env::temp_dir().join(format!("snakephase-pd-bad-{}", std::process::id()));
    let csv = dir.join("pd.csv");
    for args in [
        ["--kp", "0"],
        ["--kd", "-1"],
        ["--mass", "0"],
        ["--omega", "nan"],
        ["--dt", "0"],
    ] {
        let all: Vec<&str> = ["serpentine", "pd"].into_iter().chain(args).collect();
        assert_rejected(&all, "", &csv);
    }
}
