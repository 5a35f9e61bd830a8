//! `snakephase fit`: least squares of the dynamic model's steady-state
//! phase shifts against measured ones (by default Table 1 of Dear et al.,
//! IJRR 2020), fitting one spring and one damper shared by every joint; the
//! fitted robot is written as a `simulate dynamic --config` file.

use std::path::PathBuf;

use crate::jobs::fit::{table1, FitJob, FitParam, FitRow, DATA_COLUMNS, SCALED_ROBOT};
use anyhow::Result;

use super::robot_args::{DynamicRobotArgs, LinkLengthArg, LinksArg};
use super::usage;

/// The robot whose spring and damper are fitted: the dynamic model's link
/// length, masses and inertia (the springs and dampers are the unknowns, so
/// they are no options here). The defaults are the physically scaled robot
/// of the sweep figures ([`snakephase::model::dynamics::SCALED_ROBOT`]).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct FitRobotArgs {
    /// Link mass M^l, kg.
    #[arg(long, allow_hyphen_values = true, default_value_t = SCALED_ROBOT.mass_link_kg)]
    pub(crate) mass_link: f64,
    /// Joint point mass M^j, kg.
    #[arg(long, allow_hyphen_values = true, default_value_t = SCALED_ROBOT.mass_joint_kg)]
    pub(crate) mass_joint: f64,
    /// Link moment of inertia J, kg·m².
    #[arg(long, allow_hyphen_values = true, default_value_t = SCALED_ROBOT.inertia_kg_m2)]
    pub(crate) inertia: f64,
    /// Link length R, m.
    #[arg(long, allow_hyphen_values = true, default_value_t = SCALED_ROBOT.link_length_m)]
    pub(crate) link_length: f64,
}

impl FitRobotArgs {
    /// The same robot as the shared dynamic options (spring and damper
    /// left at their defaults: the fit replaces them).
    fn dynamic(&self) -> DynamicRobotArgs {
        DynamicRobotArgs {
            mass_link: Some(self.mass_link),
            mass_joint: Some(self.mass_joint),
            inertia: Some(self.inertia),
            link_length: LinkLengthArg {
                link_length: Some(self.link_length),
            },
            ..DynamicRobotArgs::default()
        }
    }
}

/// Arguments of `snakephase fit`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Number of links.
    #[command(flatten)]
    pub(crate) links: LinksArg,
    /// Measured data, CSV whose first line is the header
    /// `amplitude_deg,frequency_hz,phase_shift_s` (columns in any order,
    /// found by name; phase shift: lag of a2 behind a1, s); default: Table 1
    /// of Dear et al., IJRR 2020 (the 20° row left out: the robot did not
    /// move).
    #[arg(long, value_name = "FILE")]
    pub(crate) data: Option<PathBuf>,
    /// Spring bounds and start, N·m/rad: `LO:HI:START`.
    #[arg(long, default_value = "1e-4:1:0.01")]
    pub(crate) spring_fit: String,
    /// Damper bounds and start, N·m·s/rad: `LO:HI:START`.
    #[arg(long, default_value = "1e-5:1:0.001")]
    pub(crate) damping_fit: String,
    /// Most Levenberg–Marquardt iterations per start.
    #[arg(long, default_value_t = 20)]
    pub(crate) max_iter: usize,
    /// Starts of the fit: the given START, then STARTS − 1 more spread over
    /// the bounds (the residual has several local minima, and a local
    /// search from one start can end in a poor one); the lowest wins.
    #[arg(long, default_value_t = 4)]
    pub(crate) starts: usize,
    /// Most input periods per steady-state run.
    #[arg(long, default_value_t = 400)]
    pub(crate) max_cycles: usize,
    /// Steady when the passive state changes by less than this per period.
    #[arg(long, default_value_t = 1e-6)]
    pub(crate) steady_tol: f64,
    /// The robot (its spring and damper are fitted).
    #[command(flatten)]
    pub(crate) robot: FitRobotArgs,
    /// The fitted robot as a `simulate dynamic --config` TOML file.
    #[arg(long, value_name = "FILE")]
    pub(crate) config_out: Option<PathBuf>,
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

/// Reads `--data`: a header line naming the three [`DATA_COLUMNS`] (in any
/// order: each column is found by its name), then one row of numbers per
/// line; blank lines and `#` comments are skipped. A file whose first line
/// holds numbers has no header and is refused (its first row would otherwise
/// be lost or its columns guessed).
fn read_rows(path: &std::path::Path) -> Result<Vec<FitRow>> {
    let name = path.display();
    let bytes = snakephase::export::read_input(path, "--data", MAX_DATA_BYTES).map_err(usage)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| usage(format!("cannot read --data {name}: not UTF-8 text")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !(l.trim().is_empty() || l.trim_start().starts_with('#')));
    let Some((_, header)) = lines.next() else {
        return Err(usage(format!("--data {name} is empty")));
    };
    let cells: Vec<&str> = header.split(',').map(str::trim).collect();
    if cells.iter().all(|c| c.parse::<f64>().is_ok()) {
        return Err(usage(format!(
            "--data {name} has no header: its first line must name the columns {}",
            DATA_COLUMNS.join(",")
        )));
    }
    let mut index = [0usize; 3];
    for (slot, want) in index.iter_mut().zip(DATA_COLUMNS) {
        *slot = match cells.iter().position(|c| *c == want) {
            Some(k) => k,
            None => {
                return Err(usage(format!(
                    "--data {name}: the header '{header}' has no column '{want}' (it must name {})",
                    DATA_COLUMNS.join(",")
                )))
            }
        };
    }
    if let Some(other) = cells.iter().find(|c| !DATA_COLUMNS.contains(c)) {
        return Err(usage(format!(
            "--data {name}: unknown column '{other}' (the columns are {})",
            DATA_COLUMNS.join(",")
        )));
    }
    if cells.len() != DATA_COLUMNS.len() {
        return Err(usage(format!(
            "--data {name}: the header '{header}' names a column twice"
        )));
    }
    let mut rows = Vec::new();
    for (k, line) in lines {
        if rows.len() == MAX_DATA_ROWS {
            return Err(usage(format!(
                "--data {name} has over {MAX_DATA_ROWS} data rows"
            )));
        }
        let bad = || {
            usage(format!(
                "--data {name} line {}: three numbers expected",
                k + 1
            ))
        };
        let v: Vec<f64> = line
            .split(',')
            .map(|c| c.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        if v.len() != 3 {
            return Err(bad());
        }
        rows.push(FitRow {
            amplitude_rad: v[index[0]].to_radians(),
            frequency_hz: v[index[1]],
            phase_shift_secs: v[index[2]],
        });
    }
    if rows.is_empty() {
        return Err(usage(format!("--data {name} has no data rows")));
    }
    Ok(rows)
}

/// Runs `snakephase fit`: the fitted parameters, the residual and the
/// per-row comparison on stdout, the config file as asked.
///
/// # Errors
/// [`super::UsageError`] for bad input (no data rows, bad bounds); model and
/// I/O failures.
pub(crate) fn run(a: Args) -> Result<()> {
    let spring = param("spring-fit", &a.spring_fit)?;
    let damping = param("damping-fit", &a.damping_fit)?;
    if !(1..=200).contains(&a.max_iter)
        || !(2..=100_000).contains(&a.max_cycles)
        || !(1..=64).contains(&a.starts)
    {
        return Err(usage(
            "--max-iter must be 1..=200, --max-cycles 2..=100000 and --starts 1..=64",
        ));
    }
    if !(a.steady_tol.is_finite() && a.steady_tol > 0.0) {
        return Err(usage("--steady-tol must be positive"));
    }
    let rows = match &a.data {
        Some(p) => read_rows(p)?,
        None => table1(),
    };
    let job = FitJob {
        model: a.robot.dynamic().model_a1(a.links.get())?,
        rows,
        spring,
        damping,
        max_iter: a.max_iter,
        starts: a.starts,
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
        "RMS residual {:.4} s over {} rows, {} iterations from {} start(s); {}",
        fit.rms_secs,
        job.rows.len(),
        fit.iterations,
        fit.runs.len(),
        fit.stop
    );
    if fit.runs.len() > 1 {
        outln!("start_spring,start_damping,spring,damping,rms_s");
        for r in &fit.runs {
            outln!(
                "{:.4e},{:.4e},{:.6},{:.6},{:.4}",
                r[0],
                r[1],
                r[2],
                r[3],
                r[4]
            );
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args as _, FromArgMatches as _};

    /// `fit --help` as clap renders it.
    fn help() -> String {
        Args::augment_args(clap::Command::new("fit"))
            .render_long_help()
            .to_string()
    }

    /// The `[default: …]` the help states for `flag`.
    fn stated_default(text: &str, flag: &str) -> Option<f64> {
        let block = text.split(&format!("{flag} <")).nth(1)?;
        let block = block.split("\n      --").next()?;
        let v = block.split("[default: ").nth(1)?.split(']').next()?;
        v.parse().ok()
    }

    #[test]
    fn help_states_the_robot_the_fit_uses() {
        let text = help();
        let m = Args::augment_args(clap::Command::new("fit"))
            .try_get_matches_from(["fit"])
            .unwrap();
        let a = Args::from_arg_matches(&m).unwrap();
        let model = a.robot.dynamic().model_a1(a.links.get()).unwrap();
        let p = model.params();
        let used = [
            ("--mass-link", p.mass_link_kg, SCALED_ROBOT.mass_link_kg),
            ("--mass-joint", p.mass_joint_kg, SCALED_ROBOT.mass_joint_kg),
            ("--inertia", p.inertia_kg_m2, SCALED_ROBOT.inertia_kg_m2),
            (
                "--link-length",
                model.snake().link_length(),
                SCALED_ROBOT.link_length_m,
            ),
        ];
        for (flag, model_value, constant) in used {
            assert_eq!(model_value, constant, "{flag}: the fit's model");
            assert_eq!(
                stated_default(&text, flag),
                Some(model_value),
                "{flag}: help says otherwise:\n{text}"
            );
        }
        // The spring and damper are fitted: no options for them.
        assert!(
            !text.contains("--spring <") && !text.contains("--damping <"),
            "{text}"
        );
    }

    #[test]
    fn data_header_is_read_by_name() {
        let dir = std::env::temp_dir().join(format!("snakephase-fit-data-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let ok = file(
            "ok.csv",
            "amplitude_deg,frequency_hz,phase_shift_s\n30,0.3,1.43\n",
        );
        let swapped = file(
            "swap.csv",
            "phase_shift_s,frequency_hz,amplitude_deg\n1.43,0.3,30\n",
        );
        let (a, b) = (read_rows(&ok).unwrap(), read_rows(&swapped).unwrap());
        assert_eq!(a, b);
        assert_eq!(a[0].phase_shift_secs, 1.43);
        for (name, text, says) in [
            ("bare.csv", "30,0.3,1.43\n40,0.3,0.976\n", "no header"),
            (
                "typo.csv",
                "amplitude_deg,frequency,phase_shift_s\n30,0.3,1.43\n",
                "no column 'frequency_hz'",
            ),
            (
                "extra.csv",
                "amplitude_deg,frequency_hz,phase_shift_s,x\n30,0.3,1.43,1\n",
                "unknown column 'x'",
            ),
            (
                "twice.csv",
                "amplitude_deg,frequency_hz,phase_shift_s,amplitude_deg\n30,0.3,1.43,1\n",
                "names a column twice",
            ),
        ] {
            let err = read_rows(&file(name, text)).unwrap_err().to_string();
            assert!(err.contains(says), "{name}: {err}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
