//! The animation of a run (frame count, size, and the last frame as shown
//! against the rendered frame; frames a cycle, the shape-space path of a
//! frame, the camera window), the colour rule of the height map, and the
//! wrapping of caption lines to their box; goldens of a kinematic and a
//! dynamic run figure and of three animation frames (both backends, FLIP),
//! and the caption's BVI against its Stokes estimate.

use std::sync::Arc;

use super::run::{caption_panel, fit_caption, frame_figure, loop_panel, run_figure_sized, RunPlot};
use super::run_figure::{
    animate, coarser, cycle_numbers, frame_samples, height_grid, height_of, plot, Drawing, RunView,
};
use crate::field::{self, BodyRow, Component};
use crate::gait::{JointInput, Sinusoid};
use crate::gpu::{Backend, Context};
use crate::model::dynamics::{DynamicModel, DynamicParams};
use crate::model::{Commanded, Joint, Snake};
use crate::render::compare::Thresholds;
use crate::render::golden::{self, GoldenDirs};
use crate::sim::dynamic::{DynamicRun, DynamicSim};
use crate::sim::integrator::Options;
use crate::sim::kinematic::{self, CommandInput, KinematicRun, KinematicSetup};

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
    kinematic_run_of(2.0)
}

/// [`kinematic_run`] over `cycles` cycles.
fn kinematic_run_of(cycles: f64) -> (Snake, KinematicRun) {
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
    let run = kinematic::simulate(setup, cycles * std::f64::consts::TAU, &opts).unwrap();
    (snake, run)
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

/// The plot of a run with its height map evaluated on the CPU at 96²
/// (the goldens test the drawing, not the field engine).
fn cpu_plot<'a>(v: &RunView<'a>, d: &Drawing) -> RunPlot<'a> {
    let n = cycle_numbers(v).unwrap();
    let grid = height_grid(v, &n.slices, d.height, 96).unwrap();
    let f = field::cpu::evaluate(&grid, d.height, None).unwrap();
    plot(v, d, &n, Some(height_of(&f)))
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
    let ctx = Context::new(Backend::Vulkan).unwrap();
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
    let k = *frame_samples(&run.trajectory, p.period_secs, 24)
        .last()
        .unwrap();
    let coarse = RunPlot {
        height: p.height.as_ref().map(|m| coarser(m, 64)),
        ..p.clone()
    };
    let want = crate::render::render_rgba(&ctx, &frame_figure(&coarse, k, 160, 96)).unwrap();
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

/// Caption lines too wide for the box are wrapped at their item gaps first,
/// every piece fits, and no text is lost.
#[test]
fn caption_lines_wrap_to_the_box() {
    use crate::figure::text::layout_line;
    use crate::plots::run::wrap_caption;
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

/// The default animation shows the last three cycles at no fewer than
/// `FRAMES_PER_CYCLE` frames each, not the whole run.
#[test]
fn default_animation_resolves_the_last_cycles() {
    use super::run_figure::{FRAMES_PER_CYCLE, MIN_FRAMES};
    let (_, run) = kinematic_run_of(8.0);
    let tr = &run.trajectory;
    let period = std::f64::consts::TAU;
    let t1 = *tr.t_secs.last().unwrap();
    let d = Drawing::default();
    let ks = frame_samples(tr, period, d.frames);
    assert_eq!(ks.len(), d.frames);
    let times: Vec<f64> = ks.iter().map(|&k| tr.t_secs[k]).collect();
    assert!(times.windows(2).all(|w| w[1] >= w[0]), "{times:?}");
    let shown = d.frames / FRAMES_PER_CYCLE;
    assert_eq!(shown, 3);
    assert!(
        times[0] >= t1 - shown as f64 * period - 1e-9,
        "{}",
        times[0]
    );
    // Frames a cycle apart by at most 1/FRAMES_PER_CYCLE of the period
    // (and the sample step the frames are rounded to).
    let dt = tr.t_secs[1] - tr.t_secs[0];
    let gap = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap <= period / FRAMES_PER_CYCLE as f64 + dt + 1e-9, "{gap}");
    let span = times[times.len() - 1] - times[0];
    assert!(span >= (shown as f64 - 0.1) * period, "{span}");
    // The fewest frames asked still give a whole cycle at that rate.
    let ks = frame_samples(tr, period, MIN_FRAMES);
    let span = tr.t_secs[ks[ks.len() - 1]] - tr.t_secs[ks[0]];
    assert!(span <= period + 1e-9, "{span}");
    // A run shorter than the cycles asked is shown whole, the frames closer.
    let (_, short) = kinematic_run_of(2.0);
    let ks = frame_samples(&short.trajectory, period, d.frames);
    assert_eq!(ks[0], 0);
}

/// Frame k's shape-space panel draws the path up to sample k only.
#[test]
fn frame_shape_path_stops_at_its_sample() {
    let (snake, run) = kinematic_run_of(3.0);
    let cmd = [0, 1];
    let v = kinematic_view(snake, &run, &cmd);
    let d = Drawing::default();
    let p = cpu_plot(&v, &d);
    let pts: Vec<[f64; 2]> = run.trajectory.b_rad.iter().map(|b| [b[0], b[1]]).collect();
    for k in [5, pts.len() / 3, pts.len() / 2 + 7] {
        let panel = loop_panel(&p, Some(k));
        let past = &pts[..=k];
        let mut drawn = 0;
        for l in &panel.layers {
            if let crate::figure::Layer::Polyline(pl) = l {
                for q in &pl.points {
                    assert!(
                        past.contains(q),
                        "frame {k} draws {q:?}, not in samples 0..={k}"
                    );
                    drawn += 1;
                }
            }
        }
        assert!(drawn > 0);
        // Samples after k that the path has not visited before are absent.
        let future: Vec<&[f64; 2]> = pts[k + 1..].iter().filter(|q| !past.contains(q)).collect();
        assert!(!future.is_empty());
        // The axes stay fixed from frame to frame.
        assert_eq!(panel.x.range, loop_panel(&p, Some(0)).x.range);
        assert!(panel.x.range.is_some() && panel.y.range.is_some());
    }
}

/// The workspace panel of each frame is a window a few body lengths wide
/// centred on the robot, which it contains; the window moves with it.
#[test]
fn camera_window_follows_the_robot() {
    use super::run::CAMERA_BODY_LENGTHS;
    let (snake, run) = kinematic_run_of(6.0);
    let cmd = [0, 1];
    let v = kinematic_view(snake, &run, &cmd);
    let p = cpu_plot(&v, &Drawing::default());
    let tr = &run.trajectory;
    let body = snake.links() as f64 * snake.link_length();
    let mut centres = Vec::new();
    for k in [0, tr.len() / 2, tr.len() - 1] {
        let fig = frame_figure(&p, k, 640, 360);
        let ws = &fig.panels[0];
        let (Some(xr), Some(yr)) = (ws.x.range, ws.y.range) else {
            panic!("frame {k}: no fixed window");
        };
        assert!(((xr.1 - xr.0) - CAMERA_BODY_LENGTHS * body).abs() < 1e-9);
        assert!(((yr.1 - yr.0) - CAMERA_BODY_LENGTHS * body).abs() < 1e-9);
        for q in tr.link_poses_world(&snake, k) {
            // Each link centre, and its ends half a link either side.
            let r = 0.5 * snake.link_length();
            assert!(
                q[0] - r > xr.0 && q[0] + r < xr.1,
                "frame {k}: {q:?} outside {xr:?}"
            );
            assert!(
                q[1] - r > yr.0 && q[1] + r < yr.1,
                "frame {k}: {q:?} outside {yr:?}"
            );
        }
        assert!(ws
            .layers
            .iter()
            .any(|l| matches!(l, crate::figure::Layer::Robot(_))));
        centres.push([0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1)]);
    }
    let moved = (centres[2][0] - centres[0][0]).hypot(centres[2][1] - centres[0][1]);
    let travelled = (tr.g_world[tr.len() - 1][0] - tr.g_world[0][0])
        .hypot(tr.g_world[tr.len() - 1][1] - tr.g_world[0][1]);
    assert!(
        travelled > 0.1 && moved > 0.5 * travelled,
        "{moved} vs {travelled}"
    );
}

/// The height map follows the colour rule: dA_x of this loop's box is
/// signed (diverging about 0); |values| of a one-signed field get a
/// sequential map from 0.
#[test]
fn height_map_colours_follow_the_sign_of_the_data() {
    use crate::field::{BodyRow, Component};
    use crate::figure::Colormap;
    let (snake, run) = kinematic_run();
    let cmd = [0, 1];
    let v = kinematic_view(snake, &run, &cmd);
    let n = cycle_numbers(&v).unwrap();
    let grid = height_grid(&v, &n.slices, Component::DA(BodyRow::X), 48).unwrap();
    let f = field::cpu::evaluate(&grid, Component::DA(BodyRow::X), None).unwrap();
    // dA_x is positive over this box: sequential from 0.
    let h = height_of(&f);
    assert_eq!(h.colormap, Colormap::VIRIDIS);
    assert!(h.range.0 == 0.0 && h.range.1 > 0.0, "{:?}", h.range);
    // Made signed (negated over the left half of the box): diverging.
    let mut signed = f.clone();
    let nx = signed.nx();
    if let field::Values::F64(vals) = &mut signed.values {
        for (k, x) in vals.iter_mut().enumerate() {
            if k % nx < nx / 2 {
                *x = -*x;
            }
        }
    }
    let h = height_of(&signed);
    assert_eq!(h.colormap, Colormap::RED_BLUE);
    assert!((h.range.0 + h.range.1).abs() < 1e-12, "{:?}", h.range);
    assert!(h.label.contains("R/rad²"), "{}", h.label);
    // The same field made non-negative, and non-positive.
    for sign in [1.0, -1.0] {
        let mut one = f.clone();
        if let field::Values::F64(vals) = &mut one.values {
            for x in vals.iter_mut() {
                *x = sign * x.abs();
            }
        }
        let h = height_of(&one);
        assert_eq!(h.colormap, Colormap::VIRIDIS);
        if sign > 0.0 {
            assert!(h.range.0 == 0.0 && h.range.1 > 0.0, "{:?}", h.range);
        } else {
            assert!(h.range.1 == 0.0 && h.range.0 < 0.0, "{:?}", h.range);
        }
    }
}

/// A caption wrapped by `fit_caption` lies inside its box as laid out.
#[test]
fn fitted_caption_fits_its_box() {
    use crate::figure::layout::{layout, Item, Metrics};
    use crate::figure::text::layout_line;
    use crate::figure::Figure;
    let lines = vec![
        "Body-velocity integral along the path (eq 10): (-0.4659, +0.0000, +0.0000)   Stokes (eq 11, other joints at their means): (-0.4659, +0.0000, +0.0000)".to_string(),
        "Loop: time dark → yellow, arrows on the last cycle; path starts at the green disc, ends at the red square".to_string(),
    ];
    for (w, cols) in [(400u32, 1usize), (1200, 3), (900, 2)] {
        let font = 12.0;
        let cell = w as f32 / cols as f32;
        let wrapped = fit_caption(&lines, font, cell);
        assert!(wrapped.len() > lines.len());
        let fig = Figure::new(w, 300)
            .grid(1, cols)
            .panel(caption_panel(&wrapped, font).at(0, cols - 1));
        let m = Metrics::new(fig.font_size, fig.scale);
        let right = w as f32 - m.pad - m.right_pad;
        let scene = layout(&fig);
        let mut seen = 0;
        for it in &scene.items {
            if let Item::Text {
                pos, text, size, ..
            } = it
            {
                let end = pos[0] + layout_line(text, *size).width;
                assert!(end <= right, "{w} px: {text:?} ends at {end} > {right}");
                seen += 1;
            }
        }
        assert_eq!(seen, wrapped.len());
    }
}

/// The goldens' limits, as the render goldens': lavapipe reproduces its
/// goldens exactly; llvmpipe differs in heat-map arithmetic by far less.
const LIMITS: Thresholds = Thresholds {
    mean: 0.001,
    percentile: 0.999,
    at_percentile: 0.05,
};

/// Renders `figure` on lavapipe and llvmpipe and compares both with the
/// workspace's golden `tests/golden/<name>.png` (failures to `out/`).
fn golden(name: &str, figure: &crate::figure::Figure) {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dirs = GoldenDirs {
        golden: root.join("tests/golden"),
        out: root.join("out"),
    };
    if let Err(e) = golden::check(&dirs, name, figure, &[Backend::Vulkan, Backend::Gl], LIMITS) {
        panic!("{e}");
    }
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
    golden("run_kinematic", &run_figure_sized(&p, 512, 512, 8.0));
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
    golden("run_dynamic", &run_figure_sized(&p, 512, 512, 8.0));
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
        golden(name, &frame_figure(&p, k, 480, 270));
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
    let mut stages = crate::report::Stages::default();
    let drawn = super::run_figure::draw(&v, &d, &|_, _| {}, &mut stages).unwrap();
    let gpu = drawn.numbers.stokes.unwrap();
    for r in 0..3 {
        assert!((cpu[r] - gpu[r]).abs() < 1e-5, "cpu {cpu:?} gpu {gpu:?}");
    }
}
