//! `snakephase field`: evaluate shape-space fields over a grid and write them
//! as `.npy` arrays and as one figure (PNG and/or SVG) with a panel per
//! component: heat map, colorbar, contours, vector arrows and a gait loop.

use std::path::PathBuf;
use std::time::Instant;

use crate::jobs::field::{self as job, FieldOutputs};
use anyhow::Result;
use snakephase::analysis::loops::GaitLoop;
use snakephase::engine::{Engine, FieldJob};
use snakephase::expr::Expr;
use snakephase::field::{Arctan, Axis, Component, ShapeGrid, Slice};
use snakephase::figure::Colormap;
use snakephase::gait::{parse_gaits, JointInput, Smoothness};
use snakephase::gpu::Backend;
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{sinusoid_loop, zero_to_rounding, ColourLimits, FieldPanelOptions};

use super::common_args::{GpuArgs, NpyOut, PngOut, SvgOut, TimingArgs};
use super::parse::{positive, PrecisionArg};
use super::robot_args::KinematicRobotArgs;
use super::usage;

/// Arguments of `snakephase field`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("npy", |a| a.help("Write the values (never the --arctan display scaling) as a NumPy \
        .npy array, shape (ny, nx) or (ny, nx, 2), float32 or float64 as computed; masked points \
        hold 0. Beside FILE.npy go FILE_mask.npy (uint8, shape (ny, nx): 1 = valid, 0 = masked) \
        and FILE.json (the grid: ranges, resolution, commanded pair, slices, component, \
        precision, adapter). With several components FILE.npy becomes FILE_<component>.npy and \
        the files written are named on stdout")),
    mut_arg("png", |a| a.help("Write the figure as a PNG: one panel per component, side by side")),
    mut_arg("svg", |a| a.help("Write the same figure as SVG (vector lines, real text)")),
)]
pub(crate) struct Args {
    /// The robot; the commanded pair α_i, α_j are the grid's axes (x, y).
    #[command(flatten)]
    pub(crate) robot: KinematicRobotArgs,
    /// Components, comma separated: A_x A_y A_theta (the connection's rows,
    /// arrows with --quiver), dA_x dA_y dA_theta (their curls, the height
    /// functions), DA_x DA_y DA_theta (the total Lie bracket, the corrected
    /// height functions), J_k dJ_k (passive joint k's Jacobian row and its
    /// curl), det (0 where singular).
    #[arg(long, default_value = "dA_x")]
    pub(crate) component: String,
    /// Range LO:HI of both axes, the commanded α_i (x) and α_j (y)
    /// (radians), or LO:HI,LO:HI for α_i and α_j.
    #[arg(long, default_value = "-2.5:2.5", allow_hyphen_values = true)]
    pub(crate) range: String,
    /// Resolution: N, or NXxNY.
    #[arg(long, default_value = "512")]
    pub(crate) res: String,
    /// Slice value of a non-commanded joint: `a3=0.2` or an affine expression
    /// of the commanded angles, `a2=0.5*a1+0.5*a3-0.01`. Repeatable; others are 0.
    #[arg(long = "set", value_name = "aK=EXPR")]
    pub(crate) set: Vec<String>,
    /// Hold the joints off the axes where the robot moves: at their means
    /// over a run's last period (a trajectory CSV of `simulate --csv`; the
    /// period is --period, default 2*pi) or over the first stable orbit of
    /// an `orbit kinematic|dynamic --json` file. `--set` overrides a joint.
    #[arg(long, value_name = "FILE")]
    pub(crate) slice_from: Option<PathBuf>,
    /// Display scaling v -> atan(k v)/k.
    #[arg(long, value_name = "K")]
    pub(crate) arctan: Option<f64>,
    /// Without --arctan the colour limits of the heat maps are the P-th and
    /// (100 − P)-th percentiles of the valid points (symmetric about 0 for
    /// signed fields); the colour bar's label says "(clipped)" where values
    /// lie outside. 0 shows the full range.
    #[arg(long, default_value_t = 10.0, value_name = "P")]
    pub(crate) percentile: f64,
    /// Lower colour limit of the heat maps (the field's units), overriding
    /// the percentile.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) vmin: Option<f64>,
    /// Upper colour limit of the heat maps (see --vmin).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) vmax: Option<f64>,
    /// GPU precision (f64 needs an adapter with SHADER_F64).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub(crate) precision: PrecisionArg,
    /// Evaluate on the CPU (f64 reference, all cores) instead of the GPU.
    #[arg(long)]
    pub(crate) cpu: bool,
    /// GPU backend.
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
    /// GPU memory budget for one dispatch, MiB; larger grids run in tiles.
    /// Small tiles stay in cache on software adapters: on lavapipe a 2048²
    /// grid computed in 0.26–0.35 s with 4–8 MiB tiles and 0.67 s in one
    /// 256 MiB dispatch.
    #[arg(long, default_value_t = 8)]
    pub(crate) memory_budget_mib: u64,
    /// Refuse to tile: a grid over the budget is an error.
    #[arg(long)]
    pub(crate) no_tiling: bool,
    /// The values as `.npy`.
    #[command(flatten)]
    pub(crate) npy: NpyOut,
    /// As --npy, with the displayed values atan(k v)/k (needs --arctan).
    #[arg(long, value_name = "FILE")]
    pub(crate) npy_scaled: Option<PathBuf>,
    /// The figure.
    #[command(flatten)]
    pub(crate) png: PngOut,
    /// The same figure.
    #[command(flatten)]
    pub(crate) svg: SvgOut,
    /// Number of contour levels drawn over each heat map.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub(crate) contours: usize,
    /// Draw the A_* / J_* vector components as arrows.
    #[arg(long)]
    pub(crate) quiver: bool,
    /// A sinusoidal gait loop offset1,amp1,offset2,amp2,phase (radians;
    /// expressions such as pi/2 allowed): α_i = o1 + a1 sin t, α_j = o2 + a2 sin(t + phase).
    #[arg(
        long = "loop",
        value_name = "O1,A1,O2,A2,PHASE",
        allow_hyphen_values = true
    )]
    pub(crate) gait_loop: Option<String>,
    /// Gait of a commanded joint, `aK=EXPR` in t (seconds), as in
    /// `simulate --gait`; the loop a pair traces over one --period is drawn
    /// and measured. Repeatable for several loops: gaits are taken in order
    /// and grouped into loops, each complete once it has a gait for both
    /// commanded joints (`--gait a1=E1 --gait a2=E2 --gait a1=E3 --gait
    /// a2=E4` is two loops); one value may hold a loop's pair as
    /// `'a1=E1;a2=E2'`, as in `simulate`.
    #[arg(long = "gait", value_name = "aK=EXPR", allow_hyphen_values = true)]
    pub(crate) gait: Vec<String>,
    /// Period of the --gait loop, s (default 2*pi).
    #[arg(long)]
    pub(crate) period: Option<f64>,
    /// A simulated trajectory CSV (`t,x,y,theta,a1..`, as `simulate --csv`
    /// writes): its commanded columns are drawn as a loop and measured.
    /// Repeatable.
    #[arg(long, value_name = "FILE")]
    pub(crate) trajectory: Vec<PathBuf>,
    /// JSON file with each loop's numbers: `bvi` [x, y, θ] (eq 10, ∮ −A·db),
    /// `cbvi` [x, y, θ] (the corrected estimate: the integral of the total
    /// Lie bracket D(−A) over the enclosed region, null where the loop
    /// meets a singular configuration),
    /// `stokes` per curl component (eq 11: its integral over the enclosed
    /// region on the grid, signed by orientation; null where the loop meets
    /// a singular configuration), the enclosed signed `area` and the
    /// loop's `min_abs_det`.
    #[arg(long, value_name = "FILE")]
    pub(crate) summary: Option<PathBuf>,
    /// Colormap of the heat maps (rdbu, rdylbu, spectral, piyg, prgn, puor,
    /// brbg, viridis, plasma, inferno, magma, cividis); default: rdbu for
    /// signed fields, viridis otherwise.
    #[arg(long, value_name = "NAME")]
    pub(crate) colormap: Option<String>,
    /// Device pixels per figure pixel (2 for high-DPI output).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) scale: f32,
    /// Print the adapter.
    #[arg(long, short)]
    pub(crate) verbose: bool,
    /// Stage times.
    #[command(flatten)]
    pub(crate) timing: TimingArgs,
}

/// The checked configuration of one `field` run.
#[derive(Debug, Clone)]
pub(crate) struct Config {
    /// What to evaluate.
    pub(crate) job: FieldJob,
    /// What to write.
    pub(crate) outputs: FieldOutputs,
    /// Backend for computing and rendering.
    pub(crate) backend: Backend,
}

/// Largest figure side in device pixels that `--scale` may ask for.
const MAX_FIGURE_PX: f32 = 8192.0;

/// Parses `--loop o1,a1,o2,a2,phase` (each an expression, radians).
///
/// # Errors
/// A [`super::UsageError`] naming the bad part.
pub(crate) fn parse_loop(s: &str) -> Result<Vec<[f64; 2]>> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 5 {
        return Err(usage(format!(
            "--loop '{s}' must be offset1,amp1,offset2,amp2,phase (5 numbers), got {} parts",
            parts.len()
        )));
    }
    let mut v = [0.0; 5];
    for (k, p) in parts.iter().enumerate() {
        let e = Expr::parse(p.trim(), &[]).map_err(|e| usage(format!("--loop '{s}': {e}")))?;
        let x = e.eval(|_| f64::NAN);
        if !x.is_finite() {
            return Err(usage(format!(
                "--loop '{s}': '{}' is not a finite number",
                p.trim()
            )));
        }
        v[k] = x;
    }
    // sinusoid_loop is in sines: start a quarter period later for cosines.
    let mut pts = sinusoid_loop(v[0], v[1], v[2], v[3], v[4], LOOP_POINTS);
    pts.pop();
    pts.rotate_left(LOOP_POINTS / 4);
    pts.push(pts[0]);
    Ok(pts)
}

/// Points of a loop over one period (fine enough for the BVI to 1e-5).
const LOOP_POINTS: usize = 2048;

/// The loops of the gaits `aK=EXPR` of the commanded joints over `period`.
/// Each `--gait` value holds one gait or several separated by `;`; taken in
/// order, they are grouped into loops: a loop is complete as soon as it has
/// a gait for each commanded joint. One loop is labelled "gait", several
/// "gait 1", "gait 2", ….
///
/// # Errors
/// A usage error for a malformed gait, a gait of a non-commanded joint, a
/// loop with two gaits of one joint or one left incomplete, or values that
/// are not finite.
fn gait_loops(
    snake: &Snake,
    cmd: Commanded,
    gaits: &[String],
    period: f64,
) -> Result<Vec<GaitLoop>> {
    let mut loops = Vec::new();
    let mut slots: [Option<snakephase::gait::ExprInput>; 2] = [None, None];
    for spec in parse_gaits(gaits).map_err(usage)? {
        let g = &spec.text;
        let joint = snake.joint(spec.joint).map_err(usage)?;
        let k = if joint == cmd.first {
            0
        } else if joint == cmd.second {
            1
        } else {
            return Err(usage(format!(
                "--gait '{g}': {joint} is not commanded (the grid's axes are {}, {})",
                cmd.first, cmd.second
            )));
        };
        if slots[k].is_some() {
            return Err(usage(format!(
                "--gait: two gaits for {joint} in loop {} (give {} and {} for each loop, in order)",
                loops.len() + 1,
                cmd.first,
                cmd.second
            )));
        }
        spec.input
            .check_run(0.0, period, 1025, Smoothness::Continuous)
            .map_err(usage)?;
        slots[k] = Some(spec.input);
        if let [Some(gi), Some(gj)] = &slots {
            let points = (0..=LOOP_POINTS)
                .map(|k| {
                    let t = period * k as f64 / LOOP_POINTS as f64;
                    [gi.at(t).angle_rad, gj.at(t).angle_rad]
                })
                .collect();
            loops.push(GaitLoop {
                label: format!("gait {}", loops.len() + 1),
                points,
                joints: None,
            });
            slots = [None, None];
        }
    }
    if slots.iter().any(Option::is_some) || loops.is_empty() {
        return Err(usage(format!(
            "--gait needs one gait for each commanded joint ({} and {}) in every loop",
            cmd.first, cmd.second
        )));
    }
    if let [one] = loops.as_mut_slice() {
        one.label = "gait".into();
    }
    Ok(loops)
}

/// The largest `--trajectory` file read, bytes.
const MAX_TRAJECTORY_BYTES: u64 = 2 << 30;
/// The most samples read from one `--trajectory` (160 MB of points).
const MAX_TRAJECTORY_SAMPLES: usize = 10_000_000;

/// Most samples of a trajectory whose every joint is kept for its loop's
/// body-velocity integral (~250 MB of rows at 31 joints).
const MAX_JOINT_ROWS: usize = 1_000_000;

/// The commanded columns of a trajectory CSV as a loop, with every joint's
/// column where the CSV has them.
///
/// # Errors
/// A usage error for an unreadable file or one without the columns.
fn trajectory_loop(path: &std::path::Path, cmd: Commanded) -> Result<GaitLoop> {
    let name = path.display();
    let input = snakephase::export::open_input(path, "--trajectory", MAX_TRAJECTORY_BYTES)
        .map_err(usage)?;
    let mut rd = csv::Reader::from_reader(input);
    // The reader's own limit, or the CSV's error.
    let bad = |rd: &csv::Reader<snakephase::export::BoundedInput>, e: csv::Error| {
        if !e.is_io_error() {
            return usage(format!("--trajectory {name}: {e}"));
        }
        match e.into_kind() {
            csv::ErrorKind::Io(io) => usage(snakephase::export::input_error(rd.get_ref(), io)),
            _ => usage(format!("--trajectory {name}: cannot be read")),
        }
    };
    let headers = match rd.headers() {
        Ok(h) => h.clone(),
        Err(e) => return Err(bad(&rd, e)),
    };
    let col = |j: snakephase::model::Joint| -> Result<usize> {
        let want = format!("a{}", j.number());
        headers.iter().position(|h| h.trim() == want).ok_or_else(|| {
            usage(format!(
                "--trajectory {name}: no column {want} (the commanded joints {}, {} need columns a{}, a{})",
                cmd.first,
                cmd.second,
                cmd.first.number(),
                cmd.second.number()
            ))
        })
    };
    let (ci, cj) = (col(cmd.first)?, col(cmd.second)?);
    // Every joint's column a1, a2, … as far as they go: a run's own joints
    // for the loop's body-velocity integral.
    let all: Vec<usize> = (1..)
        .map_while(|k| headers.iter().position(|h| h.trim() == format!("a{k}")))
        .collect();
    let mut joints: Vec<Vec<f64>> = Vec::new();
    let mut points = Vec::new();
    let mut rec = csv::StringRecord::new();
    for k in 0.. {
        match rd.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(bad(&rd, e)),
        }
        if points.len() == MAX_TRAJECTORY_SAMPLES {
            return Err(usage(format!(
                "--trajectory {name} has over {MAX_TRAJECTORY_SAMPLES} samples: write the run with a larger --dt-out"
            )));
        }
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| usage(format!("--trajectory {name}: row {} is not numeric", k + 2)))
        };
        points.push([num(ci)?, num(cj)?]);
        if points.len() <= MAX_JOINT_ROWS {
            joints.push(all.iter().map(|&c| num(c)).collect::<Result<_>>()?);
        }
    }
    if points.len() < 3 {
        return Err(usage(format!("--trajectory {name}: fewer than 3 samples")));
    }
    let label = path.file_name().map_or_else(
        || "trajectory".into(),
        |n| n.to_string_lossy().replace('_', "\\_"),
    );
    // Past MAX_JOINT_ROWS samples the loop keeps its commanded columns
    // only (its BVI then at the slice).
    let joints = (joints.len() == points.len()).then_some(joints);
    Ok(GaitLoop {
        label,
        points,
        joints,
    })
}

fn parse_pair(s: &str, what: &str) -> Result<(f64, f64)> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| usage(format!("{what} '{s}' must be LO:HI")))?;
    let p = |t: &str| -> Result<f64> {
        let v: f64 = t
            .trim()
            .parse()
            .map_err(|_| usage(format!("{what} '{s}': '{t}' is not a number")))?;
        if !v.is_finite() {
            return Err(usage(format!("{what} '{s}': '{t}' is not finite")));
        }
        Ok(v)
    };
    Ok((p(a)?, p(b)?))
}

/// Parses `--range`: one LO:HI for both axes or two separated by a comma.
pub(crate) fn parse_range(s: &str) -> Result<((f64, f64), (f64, f64))> {
    let parts: Vec<&str> = s.split(',').collect();
    match parts.as_slice() {
        [one] => {
            let r = parse_pair(one, "range")?;
            Ok((r, r))
        }
        [a, b] => Ok((parse_pair(a, "range")?, parse_pair(b, "range")?)),
        _ => Err(usage(format!("range '{s}' must be LO:HI or LO:HI,LO:HI"))),
    }
}

/// Parses `--res`: N or NXxNY.
pub(crate) fn parse_res(s: &str) -> Result<(usize, usize)> {
    let p = |t: &str| -> Result<usize> {
        t.trim().parse().map_err(|_| {
            usage(format!(
                "resolution '{s}' must be N or NXxNY with whole numbers"
            ))
        })
    };
    match s.split_once(['x', 'X']) {
        Some((a, b)) => Ok((p(a)?, p(b)?)),
        None => {
            let n = p(s)?;
            Ok((n, n))
        }
    }
}

/// Largest grid, in points per axis, accepted at all (beyond it the host
/// copy alone would not fit this kind of machine).
const MAX_AXIS_POINTS: usize = 32_768;

impl Args {
    /// Validates everything before any work starts.
    ///
    /// # Errors
    /// A [`super::UsageError`] naming the first problem.
    pub(crate) fn to_config(&self) -> Result<Config> {
        let snake = self.robot.snake()?;
        let commanded = self.robot.commanded(&snake)?;
        let ((xlo, xhi), (ylo, yhi)) = parse_range(&self.range)?;
        let (nx, ny) = parse_res(&self.res)?;
        if nx > MAX_AXIS_POINTS || ny > MAX_AXIS_POINTS {
            return Err(usage(format!(
                "resolution {nx}x{ny} is over the limit of {MAX_AXIS_POINTS} points per axis"
            )));
        }
        // Values (two channels at most), mask, GPU staging and the figure's
        // copy: about 64 bytes a grid point.
        super::parse::fits_in_memory(
            &format!("a {nx}x{ny} field"),
            (nx as u64) * (ny as u64) * 64,
        )?;
        super::parse::count_in("contours", self.contours, 0, super::parse::MAX_CONTOURS)?;
        let x = Axis::new(xlo, xhi, nx).map_err(usage)?;
        let y = Axis::new(ylo, yhi, ny).map_err(usage)?;
        let grid =
            self.grid_with_slices(&snake, commanded, ShapeGrid::new(snake, commanded, x, y))?;
        let components = self
            .component
            .split(',')
            .map(|c| {
                let c = Component::parse(c.trim()).map_err(usage)?;
                grid.check_component(c).map_err(usage)?;
                Ok(c)
            })
            .collect::<Result<Vec<_>>>()?;
        let arctan = self.display_scaling()?;
        let engine = if self.cpu {
            Engine::Cpu
        } else {
            Engine::Gpu(self.precision.into())
        };
        let colormap = self
            .colormap
            .as_deref()
            .map(Colormap::parse)
            .transpose()
            .map_err(usage)?;
        let loops = self.loops(&snake, commanded)?;
        if self.quiver && !components.iter().any(|c| c.channels() == 2) {
            return Err(usage(
                "--quiver draws vector components (A_x, A_y, A_theta, J_k); none was asked for",
            ));
        }
        super::parse::finite_in("scale", f64::from(self.scale), 0.1, 16.0)?;
        let widest = 550.0 * components.len() as f32 * self.scale;
        if widest > MAX_FIGURE_PX || 470.0 * self.scale > MAX_FIGURE_PX {
            return Err(usage(format!(
                "--scale {} with {} panels makes a figure over {MAX_FIGURE_PX} px wide",
                self.scale,
                components.len()
            )));
        }
        let budget_bytes = super::parse::budget_bytes("memory-budget-mib", self.memory_budget_mib)?;
        let job = FieldJob {
            grid,
            components,
            arctan,
            engine,
            budget_bytes,
        };
        if self.no_tiling {
            job.check_untiled().map_err(usage)?;
        }
        Ok(Config {
            job,
            outputs: FieldOutputs {
                npy: self.npy.path.clone(),
                npy_scaled: self.npy_scaled.clone(),
                png: self.png.path.clone(),
                svg: self.svg.path.clone(),
                figure: FieldPanelOptions {
                    contours: self.contours,
                    quiver: self.quiver,
                    gait_loop: None,
                    colormap,
                },
                limits: ColourLimits {
                    quantile: Some(self.percentile / 100.0),
                    vmin: self.vmin,
                    vmax: self.vmax,
                },
                scale: self.scale,
                loops,
                summary: self.summary.clone(),
            },
            backend: self.gpu.backend(),
        })
    }
    /// The grid with the `--slice-from` values, then each `--set aK=EXPR`
    /// slice of a joint off the axes.
    fn grid_with_slices(
        &self,
        snake: &Snake,
        commanded: Commanded,
        mut grid: ShapeGrid,
    ) -> Result<ShapeGrid> {
        if let Some(p) = &self.slice_from {
            let period = positive("period", self.period.unwrap_or(std::f64::consts::TAU))?;
            for (j, v) in super::slice_from::slices_from(p, snake, commanded, period)? {
                let joint = snake.joint(j + 1).map_err(usage)?;
                grid = grid.with_slice(joint, Slice::constant(v)).map_err(usage)?;
            }
        }
        for s in &self.set {
            let (name, expr) = s
                .split_once('=')
                .ok_or_else(|| usage(format!("--set '{s}' must be aK=VALUE")))?;
            let name = name.trim();
            let k: usize = name
                .strip_prefix('a')
                .and_then(|n| n.parse().ok())
                .ok_or_else(|| {
                    usage(format!("--set '{s}': '{name}' is not a joint name like a3"))
                })?;
            let joint = snake.joint(k).map_err(usage)?;
            if commanded.contains(joint) {
                return Err(usage(format!(
                    "--set '{s}': {joint} is commanded, so it is a grid axis and cannot be set"
                )));
            }
            let slice =
                Slice::parse(expr, commanded).map_err(|e| usage(format!("--set '{s}': {e}")))?;
            grid = grid.with_slice(joint, slice).map_err(usage)?;
        }
        Ok(grid)
    }

    /// The arctan display scaling, after checking it and the colour limits
    /// (`--vmin/--vmax/--percentile`, `--npy-scaled`).
    fn display_scaling(&self) -> Result<Option<Arctan>> {
        let arctan = match self.arctan {
            None => None,
            Some(k) if k.is_finite() && k > 0.0 => Some(Arctan(k)),
            Some(k) => {
                return Err(usage(format!(
                    "--arctan must be a positive number, got {k}"
                )))
            }
        };
        for (name, v) in [("vmin", self.vmin), ("vmax", self.vmax)] {
            if v.is_some_and(|v| !v.is_finite()) {
                return Err(usage(format!("--{name} must be a finite number")));
            }
        }
        super::parse::finite_in("percentile", self.percentile, 0.0, 49.0)?;
        if let (Some(lo), Some(hi)) = (self.vmin, self.vmax) {
            if lo >= hi {
                return Err(usage(format!("--vmin {lo} must be below --vmax {hi}")));
            }
        }
        if self.npy_scaled.is_some() && arctan.is_none() {
            return Err(usage(
                "--npy-scaled writes the --arctan display values; no --arctan was given",
            ));
        }
        Ok(arctan)
    }

    /// The overlaid loops: `--loop`, the `--gait` loops, the `--trajectory`
    /// files, in that order.
    fn loops(&self, snake: &Snake, commanded: Commanded) -> Result<Vec<GaitLoop>> {
        let mut loops = Vec::new();
        if let Some(l) = self.gait_loop.as_deref() {
            loops.push(GaitLoop {
                label: "loop".into(),
                points: parse_loop(l)?,
                joints: None,
            });
        }
        if !self.gait.is_empty() {
            let period = positive("period", self.period.unwrap_or(std::f64::consts::TAU))?;
            loops.extend(gait_loops(snake, commanded, &self.gait, period)?);
        } else if self.period.is_some() {
            return Err(usage(
                "--period sets the period of --gait loops; no --gait was given",
            ));
        }
        for p in &self.trajectory {
            loops.push(trajectory_loop(p, commanded)?);
        }
        Ok(loops)
    }
}

/// Runs `snakephase field`.
///
/// # Errors
/// Bad input as [`super::UsageError`]; GPU and I/O failures otherwise.
pub(crate) fn run(args: Args) -> Result<()> {
    let t0 = Instant::now();
    let cfg = args.to_config()?;
    let report = job::run(&cfg.job, &cfg.outputs, cfg.backend, None)?;
    for f in &report.fields {
        if let Some(largest) = zero_to_rounding(f) {
            eprintln!(
                "note: {} is zero to rounding (every |value| ≤ {largest:.1e}); drawn as 0",
                f.component.name()
            );
        }
    }
    for n in &report.loops {
        if let Some(w) = &n.warning {
            eprintln!("warning: {}: {w}; Stokes estimate not defined", n.label);
        }
    }
    if args.verbose {
        if let Some(a) = &report.adapter {
            eprintln!("{a}");
        }
        for f in report.fields.iter().filter(|f| f.valid_fraction() < 1.0) {
            eprintln!(
                "{}: {:.2}% of points masked (singular or not finite)",
                f.component.name(),
                100.0 * (1.0 - f.valid_fraction())
            );
        }
    }
    super::stdout::result(&[], &report.written)?;
    if args.timing.timing {
        for (stage, d) in &report.stages.0 {
            eprintln!("{stage:>20}: {:9.3} ms", d.as_secs_f64() * 1e3);
        }
        eprintln!(
            "{:>20}: {:9.3} ms",
            "total",
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args as _, FromArgMatches as _};
    use snakephase::field::BodyRow;
    use snakephase::model::Joint;

    /// `field --help` as clap renders it.
    fn help() -> String {
        Args::augment_args(clap::Command::new("field"))
            .render_long_help()
            .to_string()
    }

    #[test]
    fn help_names_every_component() {
        let text = help();
        let block = text
            .split("--component")
            .nth(1)
            .and_then(|b| b.split("\n      --").next())
            .unwrap_or_default()
            .to_string();
        let j = Joint::new(3).unwrap();
        let mut all = vec![Component::J(j), Component::DJ(j), Component::Det];
        for r in [BodyRow::X, BodyRow::Y, BodyRow::Theta] {
            all.extend([Component::A(r), Component::DA(r), Component::TotalDA(r)]);
        }
        for c in all {
            // J_3 is listed as J_k.
            let name = c.name().replace("_3", "_k");
            assert!(
                block.split([' ', ',', '\n', '(', ')']).any(|w| w == name),
                "--component's help does not name {name}: {block}"
            );
            assert!(Component::parse(&c.name()).is_ok());
        }
        // The default the help states is what an empty command line gets.
        let m = Args::augment_args(clap::Command::new("field"))
            .try_get_matches_from(["field"])
            .unwrap();
        let a = Args::from_arg_matches(&m).unwrap();
        assert!(
            block.contains(&format!("[default: {}]", a.component)),
            "{block}"
        );
    }
}
