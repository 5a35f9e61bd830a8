//! The run figure and animation of `simulate ... --png/--svg/--gif`:
//! goldens of a kinematic and a dynamic run figure and of three animation
//! frames (both backends, FLIP as in `render_golden.rs`), the GIF's frame
//! count, and the command line's answers to bad drawing options.

use std::sync::Arc;

use crate::common::cli::{assert_usage_error, bin_lavapipe};
use crate::common::golden::{check, Thresholds};
use snakephase::field::{self, BodyRow, Component};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::gpu::Backend;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Commanded, Joint, Snake};
use snakephase::plots::run::{frame_figure, run_figure_sized, RunPlot};
use snakephase::plots::run_figure::{
    cycle_numbers, height_grid, height_of, plot, Drawing, RunView,
};
use snakephase::sim::dynamic::{DynamicRun, DynamicSim};
use snakephase::sim::integrator::Options;
use snakephase::sim::kinematic::{self, CommandInput, KinematicRun, KinematicSetup};

/// As `render_golden.rs`: lavapipe reproduces its goldens exactly; llvmpipe
/// differs in heat-map arithmetic by far less than these limits.
const LIMITS: Thresholds = Thresholds {
    mean: 0.001,
    percentile: 0.999,
    at_percentile: 0.05,
};

fn sinusoid(offset: f64, amplitude: f64, omega: f64, phase: f64) -> Arc<dyn JointInput> {
    Arc::new(Sinusoid {
        offset,
        amplitude,
        omega,
        phase,
    })
}

/// 3 links, α1 = 0.6 + 0.4 cos t, α2 = −0.6 − 0.4 sin t: a loop clear
/// of the singular line α1 = α2, two cycles.
fn kinematic_run() -> (Snake, KinematicRun) {
    let snake = Snake::new(3, 1.0).unwrap();
    let cmd = Commanded::new(&snake, 1, 2).unwrap();
    let setup = KinematicSetup::new(
        snake,
        cmd,
        [
            CommandInput::Open(sinusoid(0.6, 0.4, 1.0, 0.0)),
            CommandInput::Open(sinusoid(-0.6, 0.4, 1.0, std::f64::consts::FRAC_PI_2)),
        ],
        Vec::new(),
    );
    let opts = Options {
        dt_out: 0.02,
        ..Options::default()
    };
    let run = kinematic::simulate(setup, 2.0 * std::f64::consts::TAU, &opts).unwrap();
    (snake, run)
}

/// Fig 13's robot: 4 links, α1 = 0.3 cos 0.5t, unit parameters, 2 cycles.
fn dynamic_run() -> (Snake, DynamicRun) {
    let snake = Snake::new(4, 1.0).unwrap();
    let model = DynamicModel::new(snake, DynamicParams::unit(3), Joint::new(1).unwrap()).unwrap();
    let mut sim = DynamicSim::new(model, sinusoid(0.0, 0.3, 0.5, 0.0));
    let y0 = sim.initial_state(0.0, [0.0; 3], &[0.0, 0.1, 0.0]).unwrap();
    let opts = Options {
        dt_out: 0.05,
        ..Options::default()
    };
    let run = sim
        .run(0.0, &y0, 8.0 * std::f64::consts::PI, &opts)
        .unwrap();
    (snake, run)
}

/// The plot of a run with its height map evaluated on the CPU at 96²
/// (the goldens test the drawing, not the field engine).
fn cpu_plot<'a>(v: &RunView<'a>, d: &Drawing) -> RunPlot<'a> {
    let n = cycle_numbers(v).unwrap();
    let grid = height_grid(v, &n.slices, d.height, 96).unwrap();
    let f = field::cpu::evaluate(&grid, d.height, None).unwrap();
    plot(v, d, &n, Some(height_of(&f)))
}

#[test]
fn golden_run_kinematic() {
    let (snake, run) = kinematic_run();
    let cmd = [0, 1];
    let v = RunView {
        snake,
        trajectory: &run.trajectory,
        zeta: Some(&run.zeta),
        commanded: &cmd,
        pair: (0, 1),
        period_secs: std::f64::consts::TAU,
    };
    let d = Drawing {
        snapshots: 4,
        ..Drawing::default()
    };
    let p = cpu_plot(&v, &d);
    check(
        "run_kinematic",
        &run_figure_sized(&p, 512, 512, 8.0),
        LIMITS,
    );
}

#[test]
fn golden_run_dynamic() {
    let (snake, run) = dynamic_run();
    let cmd = [0];
    let v = RunView {
        snake,
        trajectory: &run.trajectory,
        zeta: None,
        commanded: &cmd,
        pair: (0, 1),
        period_secs: 4.0 * std::f64::consts::PI,
    };
    let d = Drawing {
        height: Component::DA(BodyRow::Theta),
        snapshots: 3,
        ..Drawing::default()
    };
    let p = cpu_plot(&v, &d);
    check("run_dynamic", &run_figure_sized(&p, 512, 512, 8.0), LIMITS);
}

fn kinematic_view<'a>(snake: Snake, run: &'a KinematicRun, cmd: &'a [usize]) -> RunView<'a> {
    RunView {
        snake,
        trajectory: &run.trajectory,
        zeta: Some(&run.zeta),
        commanded: cmd,
        pair: (0, 1),
        period_secs: std::f64::consts::TAU,
    }
}

#[test]
fn golden_run_frames() {
    let (snake, run) = kinematic_run();
    let cmd = [0, 1];
    let v = kinematic_view(snake, &run, &cmd);
    let p = cpu_plot(&v, &Drawing::default());
    let n = run.trajectory.len();
    for (name, k) in [
        ("run_frame_0", 0),
        ("run_frame_1", n / 2),
        ("run_frame_2", n - 1),
    ] {
        check(name, &frame_figure(&p, k, 480, 270), LIMITS);
    }
}

/// The last cycle's BVI (eq 10) equals its Stokes estimate (eq 11) for a
/// 3-link loop clear of the singular line.
#[test]
fn caption_numbers_bvi_matches_stokes() {
    let (snake, run) = kinematic_run();
    let cmd = [0, 1];
    let n = cycle_numbers(&kinematic_view(snake, &run, &cmd)).unwrap();
    let (b, s) = (n.bvi.unwrap(), n.stokes.unwrap());
    for r in 0..3 {
        assert!(
            (b[r] - s[r]).abs() < 2e-3,
            "row {r}: bvi {b:?} stokes {s:?}"
        );
    }
    assert!(b[0].abs() > 0.1, "{b:?}");
}

/// The run figure's Stokes estimate (curl rows from the GPU field pass)
/// equals the CPU one of `cycle_numbers`.
#[test]
fn drawn_stokes_matches_the_cpu_estimate() {
    let (snake, run) = kinematic_run();
    let cmd = [0, 1];
    let v = kinematic_view(snake, &run, &cmd);
    let cpu = cycle_numbers(&v).unwrap().stokes.unwrap();
    let d = Drawing {
        svg: Some("unused.svg".into()),
        res: 32,
        backend: Backend::Vulkan,
        ..Drawing::default()
    };
    let mut stages = snakephase::report::Stages::default();
    let drawn = snakephase::plots::run_figure::draw(&v, &d, &|_, _| {}, &mut stages).unwrap();
    let gpu = drawn.numbers.stokes.unwrap();
    for r in 0..3 {
        assert!((cpu[r] - gpu[r]).abs() < 1e-5, "cpu {cpu:?} gpu {gpu:?}");
    }
}

const GAITS: [&str; 4] = [
    "--gait",
    "a1=0.6+0.4*cos(t)",
    "--gait",
    "a2=-0.6-0.4*sin(t)",
];

fn simulate(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    bin_lavapipe()
        .current_dir(dir)
        .args(["simulate", "kinematic", "--t-end", "7"])
        .args(GAITS)
        .args(extra)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "snakephase-workbench-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn empty(dir: &std::path::Path) -> bool {
    std::fs::read_dir(dir).unwrap().next().is_none()
}

#[test]
fn bad_drawing_options_are_usage_errors_and_write_nothing() {
    let dir = tmp("bad");
    let cases: [(&[&str], &str); 5] = [
        (&["--png", "r.png", "--height", "dJ_3"], "--height"),
        (&["--gif", "r.gif", "--frames", "0"], "--frames"),
        (&["--gif", "r.gif", "--size", "10x"], "--size"),
        (&["--png", "r.gif"], "png"),
        (&["--gif", "r.gif", "--fps", "0"], "--fps"),
    ];
    for (args, needle) in cases {
        let out = simulate(&dir, args);
        assert_usage_error(&out, needle, &args.join(" "));
        assert!(empty(&dir), "{args:?} wrote something");
    }
}

#[test]
fn no_output_prints_one_line_and_png_is_written() {
    let dir = tmp("line");
    let out = simulate(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8_lossy(&out.stdout);
    assert_eq!(line.trim_end().lines().count(), 1, "{line}");
    assert!(
        line.contains("distance per cycle") && line.contains("completed"),
        "{line}"
    );
    assert!(empty(&dir));
    let out = simulate(
        &dir,
        &[
            "--png",
            "r.png",
            "--figure-size",
            "600x300",
            "--height-res",
            "64",
            "--backend",
            "vulkan",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The result line, then the files written.
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(lines[0].contains("distance per cycle"), "{text}");
    assert_eq!(lines[1], "wrote: r.png", "{text}");
    let bytes = std::fs::read(dir.join("r.png")).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"));
}

/// `simulate dynamic --period` defaults to a single sinusoid's 2π/ω.
#[test]
fn single_sinusoid_period_is_found() {
    use snakephase::gait::parse_gait;
    use snakephase::gait::sinusoid_period;
    let p = |s: &str| sinusoid_period(&parse_gait(s).unwrap().input);
    let close = |v: Option<f64>, want: f64| v.is_some_and(|v| (v - want).abs() < 1e-9);
    assert!(close(p("a1=0.3*cos(0.5*t)"), 4.0 * std::f64::consts::PI));
    assert!(close(p("a1=0.2+0.3*sin(2*t+1)"), std::f64::consts::PI));
    assert_eq!(p("a1=0.3*cos(0.5*t)+0.1*cos(t)"), None);
    assert_eq!(p("a1=0.4"), None);
    assert_eq!(p("a1=0.1*t"), None);
}

/// A run writing its CSV to standard output keeps its result lines on
/// standard error: standard output is the CSV alone.
#[test]
fn result_lines_stay_off_a_csv_on_standard_output() {
    let dir = tmp("stdout");
    let out = simulate(&dir, &["--csv", "/dev/stdout"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(csv.starts_with("t,"), "{csv}");
    assert!(!csv.contains("distance per cycle") && !csv.contains("wrote:"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("distance per cycle") && err.contains("wrote: /dev/stdout"),
        "{err}"
    );
}
