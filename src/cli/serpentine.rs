//! `snakephase serpentine delta|pd|linkage|friction-sweep`: the serpentine
//! supplement's computations, printed as summaries and written as CSV.

use std::io::IsTerminal as _;
use std::path::PathBuf;

use anyhow::Result;
use rayon::prelude::*;

use super::common_args::CsvOut;
use super::parse::{count_in, finite_in};
use super::usage;
use crate::jobs::serpentine as serp;
use snakephase::export;
use snakephase::serpentine::delta_opt::{self, DeltaRow};
use snakephase::serpentine::friction::{self, FrictionSnake, SweepSettings};
use snakephase::serpentine::linkage::{self, Fit, Sinusoid};
use snakephase::serpentine::pd::{self, PdJoint};

/// Arguments of `snakephase serpentine`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Which computation.
    #[command(subcommand)]
    pub(crate) what: What,
}

/// The serpentine subcommands.
#[derive(Debug, clap::Subcommand)]
#[command(defer = true)]
pub(crate) enum What {
    /// δ_opt(N) (maximiser of k_δ, eq 2) against its three approximations.
    Delta(DeltaArgs),
    /// Steady state and transient of the PD-driven joint (Sec. II).
    Pd(PdArgs),
    /// Area error of an N-link linkage fitted to a half-period sinusoid (Sec. III).
    Linkage(LinkageArgs),
    /// Speed-maximising δ of a snake on anisotropic viscous friction vs δ_opt(N).
    FrictionSweep(FrictionArgs),
}

/// Arguments of `serpentine delta`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("csv", |a| a.help("Write N,delta_exact,delta_taylor2,delta_taylor4,delta_asym,err_taylor2,err_taylor4,err_asym")))]
pub(crate) struct DeltaArgs {
    /// Link counts LO:HI (inclusive) or one N; 3 ≤ N ≤ 10000.
    #[arg(long, default_value = "3:100")]
    pub(crate) links: String,
    /// The table.
    #[command(flatten)]
    pub(crate) csv: CsvOut,
}

/// Arguments of `serpentine pd`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("csv", |a| a.help("Write t,phi,phi_steady,phi_ref")))]
pub(crate) struct PdArgs {
    /// Link mass m, kg (`--mass` also accepted).
    #[arg(
        long = "mass-link",
        alias = "mass",
        value_name = "MASS_LINK",
        default_value_t = 0.2
    )]
    pub(crate) mass: f64,
    /// Link length L, m; I = mL²/12 (`--length` also accepted).
    #[arg(
        long = "link-length",
        alias = "length",
        value_name = "LINK_LENGTH",
        default_value_t = 0.1
    )]
    pub(crate) length: f64,
    /// Proportional gain k_p, N·m/rad.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) kp: f64,
    /// Derivative gain k_d, N·m·s/rad.
    #[arg(long, default_value_t = 0.005)]
    pub(crate) kd: f64,
    /// Commanded amplitude α, rad.
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub(crate) alpha: f64,
    /// Commanded angular frequency ω, rad/s (= 2π × frequency in Hz).
    #[arg(long, default_value_t = 10.0)]
    pub(crate) omega: f64,
    /// Phase offset ε, rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) epsilon: f64,
    /// Simulated time, s; when not given, 14 time constants of the
    /// transient plus three drive periods (over which the steady state is
    /// fitted).
    #[arg(long)]
    pub(crate) duration: Option<f64>,
    /// RK4 step, s; when not given, one that resolves the drive and the
    /// fastest mode.
    #[arg(long)]
    pub(crate) dt: Option<f64>,
    /// The table.
    #[command(flatten)]
    pub(crate) csv: CsvOut,
}

/// Arguments of `serpentine linkage`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("csv", |a| a.help("Write N,link_length,total_length,area_error,relative_error,lower_bound")))]
pub(crate) struct LinkageArgs {
    /// Sinusoid amplitude A.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) amplitude: f64,
    /// Sinusoid wavelength λ.
    #[arg(long, default_value_t = 4.0)]
    pub(crate) wavelength: f64,
    /// Link counts LO:HI (inclusive) or one N; 2 ≤ N ≤ 4096.
    #[arg(long, default_value = "2:256")]
    pub(crate) links: String,
    /// inscribed (joints on the curve) or tangent (total length = arc length).
    #[arg(long, default_value = "inscribed", value_parser = ["inscribed", "tangent"])]
    pub(crate) fit: String,
    /// The table.
    #[command(flatten)]
    pub(crate) csv: CsvOut,
}

/// Arguments of `serpentine friction-sweep`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("csv", |a| a.help("Write N,delta_sim,delta_opt,diff,rel_diff,speed_max,speed_at_delta_opt")))]
pub(crate) struct FrictionArgs {
    /// Link counts LO:HI (inclusive) or one N; 3 ≤ N ≤ 64.
    #[arg(long, default_value = "3:20")]
    pub(crate) links: String,
    /// Interior δ grid points in (0, π).
    #[arg(long, default_value_t = 60)]
    pub(crate) grid: usize,
    /// Joint amplitude α, rad (0.2 keeps N·α below 2π up to N = 31; at 0.5
    /// the body of N ≥ 18 coils through itself, which nothing here forbids).
    #[arg(long, default_value_t = 0.2, allow_hyphen_values = true)]
    pub(crate) alpha: f64,
    /// Angular frequency ω, rad/s (= 2π × frequency in Hz).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) omega: f64,
    /// Link length L, m (`--length` also accepted).
    #[arg(
        long = "link-length",
        alias = "length",
        value_name = "LINK_LENGTH",
        default_value_t = 0.14
    )]
    pub(crate) length: f64,
    /// Link mass m, kg; 0 = quasi-static model (`--mass` also accepted).
    #[arg(
        long = "mass-link",
        alias = "mass",
        value_name = "MASS_LINK",
        default_value_t = 1.0
    )]
    pub(crate) mass: f64,
    /// Tangential viscous coefficient c_t, N·s/m.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) ct: f64,
    /// Normal viscous coefficient c_n, N·s/m.
    #[arg(long, default_value_t = 10.0)]
    pub(crate) cn: f64,
    /// Periods simulated before measuring.
    #[arg(long, default_value_t = 2)]
    pub(crate) settle: usize,
    /// Periods measured.
    #[arg(long, default_value_t = 3)]
    pub(crate) periods: usize,
    /// Minimum RK4 steps per period.
    #[arg(long, default_value_t = 200)]
    pub(crate) steps: usize,
    /// Golden-section refinement tolerance on δ, rad (0: grid only).
    #[arg(long, default_value_t = 1e-3)]
    pub(crate) refine_tol: f64,
    /// The table.
    #[command(flatten)]
    pub(crate) csv: CsvOut,
    /// Write every grid point: N,delta,speed.
    #[arg(long, value_name = "FILE")]
    pub(crate) sweep_csv: Option<PathBuf>,
}

/// Parses `LO:HI` (inclusive) or `N`, requiring LO ≥ `min` and LO ≤ HI ≤ `max`.
///
/// # Errors
/// A [`super::UsageError`] naming the problem.
pub(crate) fn parse_links(s: &str, min: usize, max: usize) -> Result<(usize, usize)> {
    let p = |t: &str| -> Result<usize> {
        t.trim()
            .parse()
            .map_err(|_| usage(format!("--links '{s}': '{t}' is not a whole number")))
    };
    let (lo, hi) = match s.split_once(':') {
        Some((a, b)) => (p(a)?, p(b)?),
        None => {
            let n = p(s)?;
            (n, n)
        }
    };
    if lo > hi {
        return Err(usage(format!(
            "--links '{s}' is an empty range ({lo} > {hi})"
        )));
    }
    if lo < min {
        return Err(usage(format!(
            "--links '{s}': N must be at least {min}, got {lo}"
        )));
    }
    if hi > max {
        return Err(usage(format!(
            "--links '{s}': N must be at most {max}, got {hi}"
        )));
    }
    Ok((lo, hi))
}

/// Plans the given CSV outputs before any work (duplicates, folders,
/// extensions refused up front as usage errors).
fn plan(outputs: &[(&'static str, Option<&PathBuf>)]) -> Result<export::OutputSet> {
    let mut set = export::OutputSet::new();
    for (what, path) in outputs {
        if let Some(p) = path {
            set.plan(p, export::OutputKind::new(what, "csv"))
                .map_err(usage)?;
        }
    }
    Ok(set)
}

/// Stages each table and commits them all, or writes none (a non-finite
/// cell refuses the whole set).
fn write_all(mut set: export::OutputSet, tables: &[(Option<&PathBuf>, String)]) -> Result<()> {
    for (path, text) in tables {
        if let Some(p) = path {
            set.stage(p, text.as_bytes())?;
        }
    }
    set.commit().map(|_| ())
}

/// Runs `snakephase serpentine`.
///
/// # Errors
/// Bad input as [`super::UsageError`]; I/O failures otherwise.
pub(crate) fn run(args: Args) -> Result<()> {
    match args.what {
        What::Delta(a) => run_delta(&a),
        What::Pd(a) => run_pd(&a),
        What::Linkage(a) => run_linkage(&a),
        What::FrictionSweep(a) => run_friction(&a),
    }
}

fn run_delta(a: &DeltaArgs) -> Result<()> {
    let (lo, hi) = parse_links(&a.links, 3, delta_opt::MAX_DELTA_OPT_LINKS)?;
    let set = plan(&[("--csv", a.csv.path.as_ref())])?;
    let rows = delta_opt::delta_table(lo, hi).map_err(usage)?;
    if a.csv.path.is_some() {
        write_all(set, &[(a.csv.path.as_ref(), serp::delta_csv(&rows))])?;
    }
    let m = delta_opt::max_errors(&rows);
    outln!("delta_opt(N) for N = {lo}..{hi}: largest relative errors");
    for (name, (e, n)) in [
        "taylor2 sqrt(30/(3N^2-3N+2))",
        "taylor4",
        "asym 4.10/N+2.15/N^2",
    ]
    .iter()
    .zip(m)
    {
        outln!("  {name:<30} {:8.4} % at N = {n}", 100.0 * e);
    }
    if lo <= 3 && hi >= 100 {
        let (e, n) = m[2];
        let inside: Vec<DeltaRow> = rows.iter().copied().filter(|r| r.links <= 100).collect();
        let (e100, n100) = delta_opt::max_errors(&inside)[2];
        outln!(
            "  supplement: eq 4 within 2.75 % for 3 <= N <= 100: {} (true max {:.4} % at N = {n100}; over the range asked {:.4} % at N = {n})",
            if e100 < 0.0275 { "holds" } else { "FALSE" },
            100.0 * e100,
            100.0 * e
        );
    }
    Ok(())
}

fn run_pd(a: &PdArgs) -> Result<()> {
    let joint =
        PdJoint::new(a.mass, a.length, a.kp, a.kd, a.alpha, a.omega, a.epsilon).map_err(usage)?;
    let check = |name: &str, v: Option<f64>| -> Result<()> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => Err(usage(format!(
                "--{name} must be positive and finite, got {x}"
            ))),
            _ => Ok(()),
        }
    };
    check("duration", a.duration)?;
    check("dt", a.dt)?;
    let set = plan(&[("--csv", a.csv.path.as_ref())])?;
    let period = std::f64::consts::TAU / joint.omega_rad_s;
    // Default: the transient down to e^-14, then three drive periods to fit.
    let duration = a
        .duration
        .unwrap_or(14.0 / joint.decay_rate() + 3.0 * period);
    let dt = a.dt.unwrap_or(joint.default_dt_secs());
    // Every step is a CSV row: bound the run (and the file) up front.
    let steps = duration / dt;
    if steps.is_nan() || steps > pd::MAX_PD_STEPS {
        return Err(usage(format!(
            "--duration {duration} s over --dt {dt} s is {:.3e} steps, over the limit of {:.0e} (give a shorter --duration or a larger --dt)",
            steps,
            pd::MAX_PD_STEPS
        )));
    }
    let samples = joint.simulate(duration, dt);
    let ss = joint.steady_state();
    let t_from = (duration - 3.0 * period).max(0.8 * duration);
    let (fs, fc) = pd::fit_sinusoid(&samples, joint.omega_rad_s, t_from);
    let fit_amp = fs.hypot(fc);
    // Phase of the fit relative to φ_ref = α sin(ωt + ε).
    let fit_phase = fc.atan2(fs) - joint.epsilon_rad;
    if a.csv.path.is_some() {
        write_all(
            set,
            &[(a.csv.path.as_ref(), serp::pd_csv(&joint, &samples))],
        )?;
    }
    let measured = pd::measured_decay_rate(&joint, &samples, 1e-9 * joint.alpha_rad.abs());
    let sup = joint.supplement_decay_rates();
    outln!(
        "PD joint: I = mL^2/12 = {:.6e} kg m^2, {:?}damped",
        joint.inertia(),
        joint.damping()
    );
    outln!(
        "  steady state, closed form: amplitude {:.9} rad, phase {:+.9} rad",
        ss.amplitude_rad,
        ss.phase_rad
    );
    outln!(
        "  steady state, RK4 fit:     amplitude {:.9} rad, phase {:+.9} rad (dt {dt:.3e} s, {duration:.4} s)",
        fit_amp,
        snakephase::numerics::wrap_angle(fit_phase)
    );
    outln!(
        "  cos(wt) coefficient: closed form {:+.9}, supplement (eps = 0) {:+.9}; sin(wt) coefficient {:+.9} (absent from the supplement)",
        ss.cos_coeff,
        joint.supplement_cos_coefficient(),
        ss.sin_coeff
    );
    outln!(
        "  transient decay rate: true {:.6} 1/s, supplement's exponents {:.6} and {:.6} 1/s, measured {}",
        joint.decay_rate(),
        sup[0],
        sup[1],
        measured.map_or("n/a".to_string(), |m| format!("{m:.6} 1/s"))
    );
    Ok(())
}

fn run_linkage(a: &LinkageArgs) -> Result<()> {
    let s = Sinusoid::new(a.amplitude, a.wavelength).map_err(usage)?;
    let (lo, hi) = parse_links(&a.links, 2, 4096)?;
    linkage::check_links_work(lo, hi).map_err(usage)?;
    let how = Fit::parse(&a.fit).ok_or_else(|| usage(format!("unknown --fit '{}'", a.fit)))?;
    let set = plan(&[("--csv", a.csv.path.as_ref())])?;
    let fits: Vec<linkage::LinkageFit> = (lo..=hi)
        .into_par_iter()
        .map(|n| linkage::fit(&s, n, how))
        .collect::<std::result::Result<_, _>>()?;
    if a.csv.path.is_some() {
        write_all(set, &[(a.csv.path.as_ref(), serp::linkage_csv(&s, &fits))])?;
    }
    let series: Vec<(f64, f64)> = fits
        .iter()
        .map(|f| (f.links as f64, f.area_error))
        .collect();
    outln!(
        "linkage ({}) on A = {}, lambda = {}: area Alambda/pi = {:.6}, arc length {:.6}",
        a.fit,
        s.amplitude,
        s.wavelength,
        s.area(),
        s.arc_length(0.5 * s.wavelength)
    );
    if let (Some(first), Some(last)) = (fits.first(), fits.last()) {
        outln!(
            "  N = {}: error {:.6e} ({:.4} %); N = {}: error {:.6e} ({:.6} %)",
            first.links,
            first.area_error,
            100.0 * first.relative_error,
            last.links,
            last.area_error,
            100.0 * last.relative_error
        );
    }
    match linkage::loglog_slope(&series) {
        Some((slope, _)) => outln!(
            "  log-log slope {slope:.4} (the supplement's bounds: O(1/N) is -1, Omega(1/N^2) is -2)"
        ),
        None => outln!("  log-log slope: needs at least two link counts"),
    }
    Ok(())
}

fn run_friction(a: &FrictionArgs) -> Result<()> {
    let (lo, hi) = parse_links(&a.links, 3, friction::MAX_FRICTION_LINKS)?;
    // Validate everything before any work.
    FrictionSnake::new(lo, a.length, a.mass, a.ct, a.cn).map_err(usage)?;
    friction::check_gait(a.alpha, a.omega).map_err(usage)?;
    if a.grid < 3 || a.grid > 100_000 {
        return Err(usage(format!("--grid must be 3..=100000, got {}", a.grid)));
    }
    count_in("periods", a.periods, 1, 10_000)?;
    count_in("settle", a.settle, 0, 10_000)?;
    if a.steps < 8 || a.steps > 1_000_000 {
        return Err(usage(format!(
            "--steps must be 8..=1000000, got {}",
            a.steps
        )));
    }
    // Zero (grid only) or a tolerance golden section reaches in well under
    // its 200 iterations (not one below rounding of δ ~ 1 rad).
    if a.refine_tol != 0.0 {
        finite_in("refine-tol", a.refine_tol, 1e-12, 1.0)?;
    }
    let set = plan(&[
        ("--sweep-csv", a.sweep_csv.as_ref()),
        ("--csv", a.csv.path.as_ref()),
    ])?;
    let st = SweepSettings {
        grid: a.grid,
        settle_periods: a.settle,
        measure_periods: a.periods,
        steps_per_period: a.steps,
        refine_tol_rad: a.refine_tol,
    };
    let count = (hi - lo + 1) * (a.grid + 1);
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(count as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let ground = FrictionSnake::new(lo, a.length, a.mass, a.ct, a.cn).map_err(usage)?;
    let (grid, optima) =
        friction::sweep(lo, hi, &ground, a.alpha, a.omega, st, &|| bar.inc(1)).map_err(usage)?;
    bar.finish_and_clear();
    write_all(
        set,
        &[
            (a.sweep_csv.as_ref(), serp::friction_grid_csv(&grid)),
            (a.csv.path.as_ref(), serp::friction_optima_csv(&optima)),
        ],
    )?;
    outln!(
        "friction snake: alpha {} rad, omega {} rad/s, L {} m, m {} kg, c_t {}, c_n {} ({})",
        a.alpha,
        a.omega,
        a.length,
        a.mass,
        a.ct,
        a.cn,
        if a.mass == 0.0 {
            "quasi-static"
        } else {
            "with inertia"
        }
    );
    outln!("   N  delta_sim  delta_opt   diff(rad)  rel_diff  speed_max(m/s)  speed@opt/max");
    for o in &optima {
        outln!(
            "{:4}  {:9.5}  {:9.5}  {:+10.5}  {:+8.3}  {:14.6e}  {:13.5}",
            o.links,
            o.delta_sim,
            o.delta_opt,
            o.delta_sim - o.delta_opt,
            (o.delta_sim - o.delta_opt) / o.delta_opt,
            o.speed_max,
            o.speed_at_delta_opt / o.speed_max
        );
    }
    Ok(())
}
