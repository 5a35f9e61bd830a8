//! `snakephase fit`: least squares of the dynamic model's steady-state
//! phase shifts against measured ones (by default Table 1 of Dear et al.,
//! IJRR 2020), fitting one spring and one damper shared by every joint; the
//! fitted robot is written as a `simulate dynamic --config` file.

use std::path::PathBuf;

use anyhow::Result;
use snakephase::jobs::fit::{table1, FitJob, FitParam, FitRow};

use super::robot_args::DynamicRobotArgs;
use super::usage;

/// Link length of the fit's default robot, m: Dear et al.'s 3-link robot is
/// about 24 inches long, about 0.2 m per link.
const LINK_LENGTH_M: f64 = 0.2;
/// Link mass of the fit's default robot, kg (chosen: the paper gives none).
const MASS_LINK_KG: f64 = 0.1;
/// Joint (servo) point mass of the fit's default robot, kg (chosen).
const MASS_JOINT_KG: f64 = 0.05;
/// Link moment of inertia of the fit's default robot, kg·m²: a uniform
/// 0.1 kg rod of 0.2 m, m L²/12.
const INERTIA_KG_M2: f64 = 3.3e-4;

/// Arguments of `snakephase fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of links m (3..=32).
    #[arg(long, default_value_t = 3)]
    pub links: usize,
    /// Measured data, CSV with header `amplitude_deg,frequency_hz,phase_shift_s`
    /// (phase shift: lag of a2 behind a1, s); default: Table 1 of Dear et
    /// al., IJRR 2020 (the 20° row left out: the robot did not move).
    #[arg(long, value_name = "FILE")]
    pub data: Option<PathBuf>,
    /// Spring bounds and start, N·m/rad: `LO:HI:START`.
    #[arg(long, default_value = "1e-4:1:0.01")]
    pub spring_fit: String,
    /// Damper bounds and start, N·m·s/rad: `LO:HI:START`.
    #[arg(long, default_value = "1e-5:1:0.001")]
    pub damping_fit: String,
    /// Most Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 20)]
    pub max_iter: usize,
    /// Most input periods per steady-state run.
    #[arg(long, default_value_t = 400)]
    pub max_cycles: usize,
    /// Steady when the passive state changes by less than this per period.
    #[arg(long, default_value_t = 1e-6)]
    pub steady_tol: f64,
    /// Robot parameters (defaults here: a physically scaled robot, link
    /// length 0.2 m, link mass 0.1 kg, joint mass 0.05 kg, inertia
    /// 3.3e-4 kg·m²; the spring and damper given are ignored: they are fitted).
    #[command(flatten)]
    pub robot: DynamicRobotArgs,
    /// The fitted robot as a `simulate dynamic --config` TOML file.
    #[arg(long, value_name = "FILE")]
    pub config_out: Option<PathBuf>,
}

fn param(name: &str, text: &str) -> Result<FitParam> {
    let bad = || {
        usage(format!(
            "--{name} '{text}' must be LO:HI:START with 0 < LO <= START <= HI"
        ))
    };
    let v: Vec<f64> = text
        .split(':')
        .map(|p| p.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    let [lo, hi, start] = v.as_slice() else {
        return Err(bad());
    };
    let p = FitParam {
        lo: *lo,
        hi: *hi,
        start: *start,
    };
    let ok =
        lo.is_finite() && hi.is_finite() && *lo > 0.0 && lo <= hi && start >= lo && start <= hi;
    if ok {
        Ok(p)
    } else {
        Err(bad())
    }
}

/// The largest `--data` file read, bytes.
const MAX_DATA_BYTES: u64 = 16 << 20;
/// The most `--data` rows: each costs simulations to settle the fit.
const MAX_DATA_ROWS: usize = 10_000;

fn read_rows(path: &std::path::Path) -> Result<Vec<FitRow>> {
    let bytes = snakephase::export::read_input(path, "--data", MAX_DATA_BYTES).map_err(usage)?;
    let text = String::from_utf8(bytes).map_err(|_| {
        usage(format!(
            "cannot read --data {}: not UTF-8 text",
            path.display()
        ))
    })?;
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        if rows.len() == MAX_DATA_ROWS {
            return Err(usage(format!(
                "--data {} has over {MAX_DATA_ROWS} data rows",
                path.display()
            )));
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|c| c.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| usage(format!("--data line {}: three numbers expected", k + 1)))?;
        let [a, f, s] = v.as_slice() else {
            return Err(usage(format!(
                "--data line {}: three numbers expected",
                k + 1
            )));
        };
        rows.push(FitRow {
            amplitude_rad: a.to_radians(),
            frequency_hz: *f,
            phase_shift_secs: *s,
        });
    }
    if rows.is_empty() {
        return Err(usage(format!("--data {} has no data rows", path.display())));
    }
    Ok(rows)
}

/// Runs `snakephase fit`: the fitted parameters, the residual and the
/// per-row comparison on stdout, the config file as asked.
///
/// # Errors
/// [`super::UsageError`] for bad input (no data rows, bad bounds); model and
/// I/O failures.
pub fn run(a: Args) -> Result<()> {
    let spring = param("spring-fit", &a.spring_fit)?;
    let damping = param("damping-fit", &a.damping_fit)?;
    if !(1..=200).contains(&a.max_iter) || !(2..=100_000).contains(&a.max_cycles) {
        return Err(usage(
            "--max-iter must be 1..=200 and --max-cycles 2..=100000",
        ));
    }
    if !(a.steady_tol.is_finite() && a.steady_tol > 0.0) {
        return Err(usage("--steady-tol must be positive"));
    }
    let rows = match &a.data {
        Some(p) => read_rows(p)?,
        None => table1(),
    };
    let mut robot = a.robot.clone();
    robot.link_length = Some(robot.link_length.unwrap_or(LINK_LENGTH_M));
    robot.mass_link = Some(robot.mass_link.unwrap_or(MASS_LINK_KG));
    robot.mass_joint = Some(robot.mass_joint.unwrap_or(MASS_JOINT_KG));
    robot.inertia = Some(robot.inertia.unwrap_or(INERTIA_KG_M2));
    let job = FitJob {
        model: robot.model_a1(a.links)?,
        rows,
        spring,
        damping,
        max_iter: a.max_iter,
        max_cycles: a.max_cycles,
        steady_tol: a.steady_tol,
        config: a.config_out.clone(),
    };
    let fit = job.run()?;
    outln!(
        "spring {:.6} N·m/rad (bounds {}..{}, start {}), damping {:.6} N·m·s/rad (bounds {}..{}, start {})",
        fit.spring, spring.lo, spring.hi, spring.start, fit.damping, damping.lo, damping.hi, damping.start
    );
    outln!(
        "RMS residual {:.4} s over {} rows, {} iterations{}",
        fit.rms_secs,
        job.rows.len(),
        fit.iterations,
        if fit.converged {
            ""
        } else if fit.iterations < a.max_iter {
            " (stopped: no step decreased the residual further, a local minimum)"
        } else {
            " (iteration cap reached: best point so far)"
        }
    );
    outln!("amplitude_deg,frequency_hz,measured_s,simulated_s,settled");
    for (r, (s, settled)) in job.rows.iter().zip(&fit.simulated) {
        outln!(
            "{:.1},{},{},{},{}",
            r.amplitude_rad.to_degrees(),
            r.frequency_hz,
            r.phase_shift_secs,
            if s.is_finite() {
                format!("{s:.4}")
            } else {
                "folded".into()
            },
            settled
        );
    }
    if let Some(p) = &a.config_out {
        outln!("wrote {}", p.display());
    }
    Ok(())
}
