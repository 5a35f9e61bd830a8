//! Drawing a simulation run: the run figure (PNG and/or SVG; joint traces,
//! the commanded pair's loop over its height function, the workspace path
//! with robot snapshots, a caption with the per-cycle displacement, the
//! body-velocity integral of eq 10 and the Stokes estimate of eq 11) and
//! its animation (GIF). The height map is evaluated once with the field
//! engine on the GPU context that also renders every frame.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result};

use crate::analysis::{bvi, steady, stokes};
use crate::engine::FieldJob;
use crate::export;
use crate::field::{area, Axis, BodyRow, Component, Field, Precision, ShapeGrid, Slice};
use crate::figure::{Figure, ScalarGrid};
use crate::gpu::{Backend, Context};
use crate::model::{Commanded, Joint, Snake};
use crate::plots::colour::{clipped, colorbar_label, ColourScale, Sign};
use crate::plots::fields::{channel_grid, rounding_level};
use crate::plots::labels::joint_label;
use crate::plots::run::{ending_text, frame_figure, robust_range, run_figure, HeightMap, RunPlot};
use crate::render::gif::GifWriter;
use crate::report::{InputError, Stages};
use crate::sim::Trajectory;

/// Default number of robot snapshots in the workspace panel.
pub const SNAPSHOTS: usize = 5;
/// Default animation rate, frames per second.
pub const FPS: u32 = 20;
/// Fewest animation frames per gait cycle: fewer alias the gait.
pub const FRAMES_PER_CYCLE: usize = 24;
/// Default number of animation frames: the last three cycles at
/// [`FRAMES_PER_CYCLE`] a cycle.
pub const FRAMES: usize = 3 * FRAMES_PER_CYCLE;
/// Fewest animation frames accepted.
pub const MIN_FRAMES: usize = 24;
/// Default animation size, px.
pub const GIF_SIZE: (u32, u32) = (640, 360);
/// Default run-figure size, logical px.
pub const FIGURE_SIZE: (u32, u32) = (1200, 560);
/// Default height-map resolution, points per axis.
pub const HEIGHT_RES: usize = 256;

/// What to draw of a run, and where.
#[derive(Debug, Clone)]
pub struct Drawing {
    /// Run figure as PNG.
    pub png: Option<PathBuf>,
    /// The same figure as SVG.
    pub svg: Option<PathBuf>,
    /// Animation as GIF.
    pub gif: Option<PathBuf>,
    /// The height function under the loop (a `dA_*` component).
    pub height: Component,
    /// Height-map resolution, points per axis.
    pub res: usize,
    /// Robot snapshots in the workspace panel.
    pub snapshots: usize,
    /// Animation frames per second.
    pub fps: u32,
    /// Animation frames: [`FRAMES_PER_CYCLE`] a cycle over the last
    /// `frames / FRAMES_PER_CYCLE` cycles.
    pub frames: usize,
    /// Animation size, px.
    pub gif_size: (u32, u32),
    /// Run-figure size, logical px.
    pub figure_size: (u32, u32),
    /// GPU backend of the height map and the rendering.
    pub backend: Backend,
}

impl Default for Drawing {
    fn default() -> Self {
        Self {
            png: None,
            svg: None,
            gif: None,
            height: Component::DA(BodyRow::X),
            res: HEIGHT_RES,
            snapshots: SNAPSHOTS,
            fps: FPS,
            frames: FRAMES,
            gif_size: GIF_SIZE,
            figure_size: FIGURE_SIZE,
            backend: Backend::Auto,
        }
    }
}

impl Drawing {
    /// Whether anything is drawn.
    #[must_use]
    pub fn any(&self) -> bool {
        self.png.is_some() || self.svg.is_some() || self.gif.is_some()
    }
}

/// A run to draw.
#[derive(Debug, Clone, Copy)]
pub struct RunView<'a> {
    /// The robot.
    pub snake: Snake,
    /// The samples.
    pub trajectory: &'a Trajectory,
    /// Body-velocity integral ζ(t) per sample (kinematic runs).
    pub zeta: Option<&'a [[f64; 3]]>,
    /// Commanded joints, 0-based.
    pub commanded: &'a [usize],
    /// Joints of the shape-space loop, 0-based (x, y).
    pub pair: (usize, usize),
    /// Gait period, s.
    pub period_secs: f64,
}

/// The numbers of a run's last cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleNumbers {
    /// Displacement (x, y, θ) over the last full cycle, in link 1's frame
    /// at its start (R, R, rad); `None` for a run shorter than a period.
    pub displacement: Option<[f64; 3]>,
    /// The body-velocity integral over the last cycle (eq 10; R, R, rad):
    /// ∫ ξ dt of the run (its ζ) where the run carries it, else ∮ −A·db
    /// along the sampled path, every joint at its simulated value.
    pub bvi: Option<[f64; 3]>,
    /// ∬ d(−A) over the region the loop encloses at the slice (eq 11);
    /// `None` where the loop meets a singular configuration.
    pub stokes: Option<[f64; 3]>,
    /// The values the other joints are held at for the height map and the
    /// Stokes estimate: their mean over the last cycle (0-based joint, rad).
    pub slices: Vec<(usize, f64)>,
}

/// The samples of the last full period (all of a shorter run).
fn last_cycle(tr: &Trajectory, period_secs: f64) -> std::ops::Range<usize> {
    let t_last = tr.t_secs.last().copied().unwrap_or(0.0);
    let from = tr.t_secs.partition_point(|&t| t < t_last - period_secs);
    from..tr.len()
}

/// The joint angles of samples `range` of `tr` as a path of at most ~2000
/// points (the midpoint rule of the body-velocity integral is second
/// order, so thinning a dense output costs nothing), and that path's loop
/// in the plane of the 0-based joint `pair` (rad).
pub fn cycle_path(
    tr: &Trajectory,
    range: std::ops::Range<usize>,
    pair: (usize, usize),
) -> (Vec<Vec<f64>>, Vec<[f64; 2]>) {
    let step = range.len().div_ceil(2000).max(1);
    let path: Vec<Vec<f64>> = tr.b_rad[range].iter().step_by(step).cloned().collect();
    let plane = path.iter().map(|b| [b[pair.0], b[pair.1]]).collect();
    (path, plane)
}

/// Cells per axis of the Stokes estimate's grid over the loop's box.
const STOKES_CELLS: usize = 256;

/// The last cycle's displacement, BVI and Stokes estimate (on the CPU,
/// `STOKES_CELLS`² cells over the loop's box).
///
/// # Errors
/// [`InputError`] for a period the trajectory cannot be cut into.
pub fn cycle_numbers(v: &RunView<'_>) -> Result<CycleNumbers> {
    let (mut n, plane) = cycle_numbers_without_stokes(v)?;
    let cmd = Commanded::new(&v.snake, v.pair.0 + 1, v.pair.1 + 1).map_err(InputError::of)?;
    n.stokes = stokes::area_integral(&v.snake, cmd, &plane, &n.slices, STOKES_CELLS).ok();
    Ok(n)
}

/// The last cycle's numbers with no Stokes estimate yet, and the cycle's
/// loop in the plane of the pair (rad).
fn cycle_numbers_without_stokes(v: &RunView<'_>) -> Result<(CycleNumbers, Vec<[f64; 2]>)> {
    let tr = v.trajectory;
    let cycles = steady::cycles(tr, v.zeta, v.period_secs).map_err(InputError::of)?;
    let range = last_cycle(tr, v.period_secs);
    let joints = v.snake.joints();
    let slices: Vec<(usize, f64)> = (0..joints)
        .filter(|&j| j != v.pair.0 && j != v.pair.1)
        .map(|j| {
            let s: f64 = tr.b_rad[range.clone()].iter().map(|b| b[j]).sum();
            (j, s / range.len().max(1) as f64)
        })
        .collect();
    let cmd = Commanded::new(&v.snake, v.pair.0 + 1, v.pair.1 + 1).map_err(InputError::of)?;
    let (path, plane) = cycle_path(tr, range, v.pair);
    let numbers = CycleNumbers {
        displacement: cycles.last().map(|c| c.displacement_body),
        // The run's own body-velocity integral ζ over the cycle where the
        // run carries it (the summary's number); otherwise along the
        // sampled path with every joint at its simulated value.
        bvi: cycles
            .last()
            .and_then(|c| c.bvi)
            .or_else(|| bvi::loop_integral(&v.snake, cmd, &path).ok()),
        stokes: None,
        slices,
    };
    Ok((numbers, plane))
}

/// The Stokes estimate of [`cycle_numbers`] with the three curl rows and
/// det evaluated in one f32 field pass on `ctx` (the same cell-centre grid
/// over the loop's box and the same quadrature, [`area::integrate`]);
/// `None` where the loop meets a singular configuration.
///
/// # Errors
/// GPU failures.
fn stokes_gpu(
    v: &RunView<'_>,
    numbers: &CycleNumbers,
    plane: &[[f64; 2]],
    ctx: &Context,
) -> Result<Option<[f64; 3]>> {
    let n = STOKES_CELLS;
    let lo = |c: usize| plane.iter().map(|p| p[c]).fold(f64::INFINITY, f64::min);
    let hi = |c: usize| plane.iter().map(|p| p[c]).fold(f64::NEG_INFINITY, f64::max);
    let axis = |c: usize| {
        let h = (hi(c) - lo(c)) / n as f64;
        Axis::new(lo(c) + 0.5 * h, hi(c) - 0.5 * h, n).ok()
    };
    let (Some(x), Some(y)) = (axis(0), axis(1)) else {
        return Ok(None);
    };
    let cmd = Commanded::new(&v.snake, v.pair.0 + 1, v.pair.1 + 1).map_err(InputError::of)?;
    let mut grid = ShapeGrid::new(v.snake, cmd, x, y);
    for &(j, a) in &numbers.slices {
        let joint = Joint::new(j + 1).map_err(InputError::of)?;
        grid = grid
            .with_slice(joint, Slice::constant(a))
            .map_err(InputError::of)?;
    }
    if area::check_loop(&v.snake, cmd, plane, &numbers.slices, 0.0).is_err() {
        return Ok(None);
    }
    let mut components: Vec<Component> = [BodyRow::X, BodyRow::Y, BodyRow::Theta]
        .map(Component::DA)
        .to_vec();
    components.push(Component::Det);
    let fields = FieldJob::gpu(grid, components, Precision::F32, 8 << 20)
        .evaluate_gpu(ctx, Precision::F32)?;
    let [fx, fy, ft, det] = fields.as_slice() else {
        return Ok(None);
    };
    Ok(area::integrate(&[fx, fy, ft], det, plane, 1)
        .ok()
        .map(|s| [s[0], s[1], s[2]]))
}

/// The caption lines of the run figure.
#[must_use]
pub(crate) fn caption(v: &RunView<'_>, n: &CycleNumbers, height: Component) -> Vec<String> {
    let slices = if n.slices.is_empty() {
        "no other joints".to_string()
    } else {
        let s: Vec<String> = n
            .slices
            .iter()
            .map(|&(j, a)| format!("{} = {a:.3}", joint_label(j + 1)))
            .collect();
        format!("{} rad (means over the last cycle)", s.join(", "))
    };
    vec![
        format!(
            "Last cycle (T = {:.3} s), Δ(x, y, θ) in link 1's frame (R, R, rad): {}",
            v.period_secs,
            crate::report::triple(n.displacement)
        ),
        format!(
            "Body-velocity integral along the path (eq 10): {}   Stokes (eq 11, other joints at their means): {}",
            crate::report::triple(n.bvi),
            crate::report::triple(n.stokes)
        ),
        format!("Height {}: {slices}", height.markup()),
        "Loop: time dark → yellow, arrows on the last cycle; path starts at the green disc, ends at the red square".to_string(),
        format!("Ending: {}", ending_text(&v.trajectory.ending)),
    ]
}

/// The grid of the height map of `component`: the loop's box (padded by a
/// quarter of its span, at least 0.3 rad) at `res`² points, the other
/// joints at `slices` (0-based joint, rad).
///
/// # Errors
/// [`InputError`] for a component the grid cannot give.
pub fn height_grid(
    v: &RunView<'_>,
    slices: &[(usize, f64)],
    component: Component,
    res: usize,
) -> Result<ShapeGrid> {
    let tr = v.trajectory;
    let bounds = |j: usize| {
        let lo = tr.b_rad.iter().map(|b| b[j]).fold(f64::INFINITY, f64::min);
        let hi = tr
            .b_rad
            .iter()
            .map(|b| b[j])
            .fold(f64::NEG_INFINITY, f64::max);
        let pad = (0.25 * (hi - lo)).max(0.3);
        (lo - pad, hi + pad)
    };
    let ((x0, x1), (y0, y1)) = (bounds(v.pair.0), bounds(v.pair.1));
    let cmd = Commanded::new(&v.snake, v.pair.0 + 1, v.pair.1 + 1).map_err(InputError::of)?;
    let mut grid = ShapeGrid::new(
        v.snake,
        cmd,
        Axis::new(x0, x1, res).map_err(InputError::of)?,
        Axis::new(y0, y1, res).map_err(InputError::of)?,
    );
    for &(j, a) in slices {
        let joint = Joint::new(j + 1).map_err(InputError::of)?;
        grid = grid
            .with_slice(joint, Slice::constant(a))
            .map_err(InputError::of)?;
    }
    grid.check_component(component).map_err(InputError::of)?;
    Ok(grid)
}

/// An evaluated height function as drawn: the colour rule
/// ([`ColourScale`]) over robust limits, the 5th and 95th percentiles (the
/// curl grows without bound at the singular line), the colour bar with the
/// component's unit saying when values are clipped.
#[must_use]
pub fn height_of(field: &Field) -> HeightMap {
    let grid = channel_grid(field, 0);
    let data = grid
        .range()
        .map_or((-1.0, 1.0), |(a, b)| (f64::from(a), f64::from(b)));
    let limits = robust_range(&grid, 0.05).map_or(data, |(r, _)| r);
    let sign = Sign::of(data, rounding_level(field));
    let scale = ColourScale::with_table(sign, limits, None);
    let name = field.component.markup();
    let mut label = colorbar_label(field, &name);
    if clipped(&grid, scale.range) {
        label.pop();
        label.push_str(", clipped)");
    }
    HeightMap {
        grid: Arc::new(grid),
        label,
        range: scale.range,
        colormap: scale.colormap,
    }
}

/// The height map on `ctx` (f32 field pass); see [`height_grid`].
///
/// # Errors
/// GPU failures; [`InputError`] for a component the grid cannot give.
pub(crate) fn height_map(
    v: &RunView<'_>,
    slices: &[(usize, f64)],
    component: Component,
    res: usize,
    ctx: &Context,
) -> Result<HeightMap> {
    let grid = height_grid(v, slices, component, res)?;
    let job = FieldJob::gpu(grid, vec![component], Precision::F32, 8 << 20);
    let field = job
        .evaluate_gpu(ctx, Precision::F32)?
        .pop()
        .context("height map")?;
    Ok(height_of(&field))
}

/// The most samples a run figure or animation draws: a figure is a few
/// thousand pixels across, and drawing every sample of a run written at a
/// fine `--dt-out` (millions) took gigabytes for lines no one can see.
pub const MAX_DRAWN_SAMPLES: usize = 50_000;

/// Every k-th sample of `tr` and its last one, at most about
/// [`MAX_DRAWN_SAMPLES`]; `None` when `tr` has no more than that.
#[must_use]
pub(crate) fn thinned(tr: &Trajectory) -> Option<Trajectory> {
    let n = tr.len();
    if n <= MAX_DRAWN_SAMPLES {
        return None;
    }
    let step = n.div_ceil(MAX_DRAWN_SAMPLES - 1);
    let mut keep: Vec<usize> = (0..n).step_by(step).collect();
    if keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    let pick = |v: &[Vec<f64>]| -> Vec<Vec<f64>> {
        if v.len() == n {
            keep.iter().map(|&i| v[i].clone()).collect()
        } else {
            Vec::new()
        }
    };
    Some(Trajectory {
        t_secs: keep.iter().map(|&i| tr.t_secs[i]).collect(),
        g_world: keep.iter().map(|&i| tr.g_world[i]).collect(),
        b_rad: pick(&tr.b_rad),
        b_rate: pick(&tr.b_rate),
        ending: tr.ending,
        constraint_residual: tr.constraint_residual,
        stats: tr.stats,
    })
}

/// What the run figure and the animation draw of `v`.
#[must_use]
pub fn plot<'a>(
    v: &RunView<'a>,
    d: &Drawing,
    numbers: &CycleNumbers,
    height: Option<HeightMap>,
) -> RunPlot<'a> {
    RunPlot {
        snake: v.snake,
        trajectory: v.trajectory,
        commanded: v.commanded.to_vec(),
        pair: v.pair,
        height,
        period_secs: v.period_secs,
        snapshots: d.snapshots,
        caption: caption(v, numbers, d.height),
    }
}

/// The sample index of each animation frame: `frames` frames
/// [`FRAMES_PER_CYCLE`] a cycle (period `period_secs`) apart, the last at
/// the run's end, so they show the last `frames / FRAMES_PER_CYCLE`
/// cycles; a run shorter than that (or one of no positive period) is
/// shown whole, its frames evenly in time and closer.
#[must_use]
pub(crate) fn frame_samples(tr: &Trajectory, period_secs: f64, frames: usize) -> Vec<usize> {
    let (Some(&t0), Some(&t1)) = (tr.t_secs.first(), tr.t_secs.last()) else {
        return Vec::new();
    };
    let frames = frames.max(2);
    let span = (frames - 1) as f64 * period_secs / FRAMES_PER_CYCLE as f64;
    let t0 = if span.is_finite() && span > 0.0 {
        t0.max(t1 - span)
    } else {
        t0
    };
    (0..frames)
        .map(|f| {
            let t = t0 + (t1 - t0) * f as f64 / (frames - 1) as f64;
            tr.t_secs.partition_point(|&s| s < t).min(tr.len() - 1)
        })
        .collect()
}

/// Time spent in each stage of an animation, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AnimationTimes {
    /// Building the frames' figures and laying them out.
    pub layout_secs: f64,
    /// Uploads, render passes and waiting for them.
    pub render_secs: f64,
    /// Copying the frames out of the GPU.
    pub readback_secs: f64,
    /// Palette, palette mapping and LZW compression.
    pub encode_secs: f64,
}

/// Renders the animation of `plot` on `ctx`: `frames` frames of
/// `size` px, rendered in order and encoded in parallel a chunk at a
/// time; `progress(done, total)` after each frame is rendered.
///
/// # Errors
/// Render and encoding failures.
#[cfg(test)]
pub(crate) fn animate(
    plot: &RunPlot<'_>,
    d: &Drawing,
    ctx: &Context,
    progress: &dyn Fn(usize, usize),
) -> Result<Vec<u8>> {
    animate_timed(plot, d, ctx, progress).map(|(bytes, _)| bytes)
}

/// Renders the animation of `plot` on `ctx` as [`draw`] does for a GIF,
/// with the time spent in each stage.
///
/// # Errors
/// Render and encoding failures.
pub(crate) fn animate_timed(
    plot: &RunPlot<'_>,
    d: &Drawing,
    ctx: &Context,
    progress: &dyn Fn(usize, usize),
) -> Result<(Vec<u8>, AnimationTimes)> {
    let (w, h) = d.gif_size;
    let mut gif = GifWriter::new(w, h, d.fps)?;
    let ks = frame_samples(plot.trajectory, plot.period_secs, d.frames);
    // A frame's shape panel is a fraction of its height: a height map
    // finer than the frame only costs colour mapping on every frame.
    let plot = &RunPlot {
        height: plot
            .height
            .as_ref()
            .map(|m| coarser(m, (h as usize / 2).max(64))),
        ..plot.clone()
    };
    // Frames are rendered in order on this thread while the chunk before
    // is encoded (in parallel) on another; at most two chunks wait.
    let mut times = AnimationTimes::default();
    let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<crate::render::Image>>(1);
    let encoded = std::thread::scope(|scope| {
        let encoder = scope.spawn(move || -> Result<(Vec<u8>, f64)> {
            let mut secs = 0.0;
            for imgs in rx {
                let t = Instant::now();
                gif.push_all(&imgs)?;
                secs += t.elapsed().as_secs_f64();
            }
            let t = Instant::now();
            let bytes = gif.finish()?;
            Ok((bytes, secs + t.elapsed().as_secs_f64()))
        });
        let rendered = render_frames(plot, &ks, (w, h), ctx, progress, &mut times, &tx);
        drop(tx);
        let encoded = encoder
            .join()
            .map_err(|_| anyhow::anyhow!("the GIF encoder thread panicked"))?;
        rendered.and(encoded)
    });
    let (bytes, encode_secs) = encoded?;
    times.encode_secs = encode_secs;
    Ok((bytes, times))
}

/// Renders the frames of samples `ks` in chunks of four per worker
/// thread, each chunk sent to `tx` (stops early when the receiver is
/// gone); adds the layout, render and readback times to `times`.
fn render_frames(
    plot: &RunPlot<'_>,
    ks: &[usize],
    (w, h): (u32, u32),
    ctx: &Context,
    progress: &dyn Fn(usize, usize),
    times: &mut AnimationTimes,
    tx: &std::sync::mpsc::SyncSender<Vec<crate::render::Image>>,
) -> Result<()> {
    let chunk = 4 * rayon::current_num_threads().max(1);
    let mut done = 0;
    for part in ks.chunks(chunk) {
        let mut imgs = Vec::with_capacity(part.len());
        for &k in part {
            let t = Instant::now();
            let fig = frame_figure(plot, k, w, h);
            times.layout_secs += t.elapsed().as_secs_f64();
            let (img, rt) = crate::render::render_rgba_timed(ctx, &fig)?;
            times.layout_secs += rt.layout_secs;
            times.render_secs += rt.render_secs;
            times.readback_secs += rt.readback_secs;
            imgs.push(img);
            done += 1;
            progress(done, ks.len());
        }
        if tx.send(imgs).is_err() {
            // The encoder stopped on an error, which its result carries.
            break;
        }
    }
    Ok(())
}

/// `m` with its grid sampled down (nearest point) to at most `n` points per
/// axis; unchanged when it is no finer.
#[must_use]
pub(crate) fn coarser(m: &HeightMap, n: usize) -> HeightMap {
    let g = &m.grid;
    if g.nx <= n && g.ny <= n {
        return m.clone();
    }
    let (nx, ny) = (g.nx.min(n), g.ny.min(n));
    let pick = |k: usize, of: usize, to: usize| (k * (of - 1)) / (to - 1).max(1);
    let mut values = Vec::with_capacity(nx * ny);
    let mut valid = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        let sy = pick(iy, g.ny, ny);
        for ix in 0..nx {
            let p = sy * g.nx + pick(ix, g.nx, nx);
            values.push(g.values[p]);
            valid.push(g.valid[p]);
        }
    }
    HeightMap {
        grid: Arc::new(ScalarGrid::new(g.x, g.y, nx, ny, values, valid)),
        ..m.clone()
    }
}

/// Everything drawn of one run.
#[derive(Debug)]
pub struct Drawn {
    /// Files and their bytes, in write order (PNG, SVG, GIF).
    pub files: Vec<(PathBuf, Vec<u8>)>,
    /// The last cycle's numbers.
    pub numbers: CycleNumbers,
}

/// Draws `v` as `d` asks: the numbers, the height map (once), the figure
/// and the animation; the bytes of every file, not yet written.
///
/// # Errors
/// GPU, render and encoding failures; [`InputError`] for bad input that
/// shows only now.
pub fn draw(
    v: &RunView<'_>,
    d: &Drawing,
    progress: &dyn Fn(usize, usize),
    stages: &mut Stages,
) -> Result<Drawn> {
    let t = Instant::now();
    let (mut numbers, plane) = cycle_numbers_without_stokes(v)?;
    stages.push("numbers", t.elapsed());
    let t = Instant::now();
    let ctx = Context::new(d.backend)?;
    stages.push("adapter init", t.elapsed());
    let t = Instant::now();
    numbers.stokes = stokes_gpu(v, &numbers, &plane, &ctx)?;
    stages.push("stokes", t.elapsed());
    let t = Instant::now();
    let height = height_map(v, &numbers.slices, d.height, d.res, &ctx)?;
    stages.push("height map", t.elapsed());
    // The figure draws a thinned copy of a long run (its numbers above
    // come from every sample).
    let thin = thinned(v.trajectory);
    let drawn_view = RunView {
        trajectory: thin.as_ref().unwrap_or(v.trajectory),
        ..*v
    };
    let plot = plot(&drawn_view, d, &numbers, Some(height));
    let mut files = Vec::new();
    if d.png.is_some() || d.svg.is_some() {
        let t = Instant::now();
        let (w, h) = d.figure_size;
        let fig: Figure = run_figure(&plot, w, h).meta("Comment", export::command_line());
        stages.push("figure", t.elapsed());
        if let Some(p) = &d.png {
            let t = Instant::now();
            let img = crate::render::render_rgba(&ctx, &fig)?;
            let png = crate::render::encode_with(&fig, &img, &ctx.provenance())?;
            files.push((p.clone(), png));
            stages.push("render png", t.elapsed());
        }
        if let Some(p) = &d.svg {
            let t = Instant::now();
            let svg = crate::render::svg::to_svg_with(&fig, &ctx.provenance());
            files.push((p.clone(), svg.into_bytes()));
            stages.push("svg", t.elapsed());
        }
    }
    if let Some(p) = &d.gif {
        let t = Instant::now();
        let (bytes, times) = animate_timed(&plot, d, &ctx, progress)?;
        files.push((p.clone(), bytes));
        stages.push("gif", t.elapsed());
        stages.push_secs("gif layout", times.layout_secs);
        stages.push_secs("gif render", times.render_secs);
        stages.push_secs("gif readback", times.readback_secs);
        stages.push_secs("gif encode", times.encode_secs);
    }
    Ok(Drawn { files, numbers })
}
