//! The run figure and animation of `simulate ... --png/--svg/--gif`:
//! goldens of a kinematic and a dynamic run figure and of three animation
//! frames (both backends, FLIP as in `render_golden.rs`), the GIF's frame
//! count, and the command line's answers to bad drawing options.

#[path = "common/cli.rs"]
mod cli;
mod common;

use std::sync::Arc;

use cli::{assert_usage_error, bin_lavapipe};
use common::golden::{check, context, Thresholds};
use snakephase::field::{self, BodyRow, Component};
use snakephase::figures::kit::run::{frame_figure, run_figure_sized, RunPlot};
use snakephase::gait::{JointInput, Sinusoid};
use snakephase::gpu::Backend;
use snakephase::jobs::run_figure::{
    animate, coarser, cycle_numbers, frame_samples, height_grid, height_of, plot, Drawing, RunView,
};
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Commanded, Joint, Snake};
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

/// Number of frames of a GIF and its size.
fn gif_frames(bytes: &[u8]) -> (usize, (u16, u16)) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(std::io::Cursor::new(bytes)).unwrap();
    let size = (dec.width(), dec.height());
    let mut n = 0;
    while dec.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    (n, size)
}

#[test]
fn gif_has_the_requested_frames() {
    let (snake, run) = kinematic_run();
    let cmd = [0, 1];
    let v = kinematic_view(snake, &run, &cmd);
    let d = Drawing {
        frames: 24,
        gif_size: (160, 96),
        ..Drawing::default()
    };
    let p = cpu_plot(&v, &d);
    let ctx = context(Backend::Vulkan);
    let calls = std::cell::Cell::new(0);
    let bytes = animate(&p, &d, &ctx, &|_, total| {
        calls.set(calls.get() + 1);
        assert_eq!(total, 24);
    })
    .unwrap();
    assert_eq!(calls.get(), 24);
    assert_eq!(gif_frames(&bytes), (24, (160, 96)));
    // The last frame as shown (frames composited) is the rendered frame up
    // to the palette's error.
    let shown = last_frame_shown(&bytes);
    let k = *frame_samples(&run.trajectory, 24).last().unwrap();
    let coarse = RunPlot {
        height: p.height.as_ref().map(|m| coarser(m, 64)),
        ..p.clone()
    };
    let want = snakephase::render::render_rgba(&ctx, &frame_figure(&coarse, k, 160, 96)).unwrap();
    let mut err: Vec<u8> = shown
        .iter()
        .zip(&want.rgba)
        .map(|(a, b)| a.abs_diff(*b))
        .collect();
    err.sort_unstable();
    let mean = err.iter().map(|&e| f64::from(e)).sum::<f64>() / err.len() as f64;
    let p99 = err[err.len() * 99 / 100];
    eprintln!("gif palette error: mean {mean:.3}, 99th percentile {p99}");
    assert!(
        mean < 3.0 && p99 <= 24,
        "mean {mean}, 99th percentile {p99}"
    );
}

/// The RGBA pixels shown after the last frame of a GIF (frames composited
/// over the kept previous ones).
fn last_frame_shown(bytes: &[u8]) -> Vec<u8> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::io::Cursor::new(bytes)).unwrap();
    let w = usize::from(dec.width());
    let mut screen = vec![0u8; w * usize::from(dec.height()) * 4];
    while let Some(f) = dec.read_next_frame().unwrap() {
        let (l, t, fw) = (
            usize::from(f.left),
            usize::from(f.top),
            usize::from(f.width),
        );
        for (i, px) in f.buffer.chunks_exact(4).enumerate() {
            if px[3] != 0 {
                let at = 4 * ((t + i / fw) * w + l + i % fw);
                screen[at..at + 4].copy_from_slice(px);
            }
        }
    }
    screen
}

/// Caption lines too wide for the box are wrapped at their item gaps first,
/// every piece fits, and no text is lost.
#[test]
fn caption_lines_wrap_to_the_box() {
    use snakephase::figure::text::layout_line;
    use snakephase::figures::kit::run::wrap_caption;
    let line = "Body-velocity integral (eq 10): (-0.4659, +0.0000, +0.0000)   Stokes (eq 11): (-0.4659, +0.0000, +0.0000)".to_string();
    let width = layout_line(&line, 9.0).width;
    let out = wrap_caption(std::slice::from_ref(&line), 9.0, 0.75 * width);
    assert_eq!(out.len(), 2, "{out:?}");
    assert!(out[1].trim_start().starts_with("Stokes"), "{out:?}");
    for l in &out {
        assert!(layout_line(l, 9.0).width <= 0.75 * width, "{l}");
    }
    let words = |s: &str| s.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    assert_eq!(words(&out.join(" ")), words(&line));
    // A line that fits is kept as it is.
    assert_eq!(
        wrap_caption(std::slice::from_ref(&line), 9.0, width + 1.0),
        vec![line]
    );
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
    let mut stages = snakephase::jobs::Stages::default();
    let drawn = snakephase::jobs::run_figure::draw(&v, &d, &|_, _| {}, &mut stages).unwrap();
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
    assert!(out.stdout.is_empty());
    let bytes = std::fs::read(dir.join("r.png")).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"));
}

/// `simulate dynamic --period` defaults to a single sinusoid's 2π/ω.
#[test]
fn single_sinusoid_period_is_found() {
    use snakephase::gait::parse_gait;
    use snakephase::jobs::simulate::sinusoid_period;
    let p = |s: &str| sinusoid_period(&parse_gait(s).unwrap().input);
    let close = |v: Option<f64>, want: f64| v.is_some_and(|v| (v - want).abs() < 1e-9);
    assert!(close(p("a1=0.3*cos(0.5*t)"), 4.0 * std::f64::consts::PI));
    assert!(close(p("a1=0.2+0.3*sin(2*t+1)"), std::f64::consts::PI));
    assert_eq!(p("a1=0.3*cos(0.5*t)+0.1*cos(t)"), None);
    assert_eq!(p("a1=0.4"), None);
    assert_eq!(p("a1=0.1*t"), None);
}
