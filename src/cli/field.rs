//! `snakephase field`: evaluate shape-space fields over a grid and write them
//! as `.npy` arrays and as one figure (PNG and/or SVG) with a panel per
//! component: heat map, colorbar, contours, vector arrows and a gait loop.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};

use super::usage;
use crate::expr::Expr;
use crate::field::{self, Arctan, Axis, Component, Field, Precision, ShapeGrid, Slice, Values};
use crate::figure::Colormap;
use crate::figures::kit::fields::{field_figure, sinusoid_loop, FieldPanelOptions};
use crate::gpu::{self, Backend};
use crate::model::{Commanded, Snake};
use crate::output;

/// Arguments of `snakephase field`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of links m (3..=32).
    #[arg(long, default_value_t = 3)]
    pub links: usize,
    /// The two commanded joints i,j (1-based): the grid's axes α_i (x) and α_j (y).
    #[arg(long, default_value = "1,2")]
    pub commanded: String,
    /// Components, comma separated: A_x A_y A_theta dA_x dA_y dA_theta J_k dJ_k det.
    #[arg(long, default_value = "dA_x")]
    pub component: String,
    /// Range LO:HI of both axes (radians), or LO:HI,LO:HI for α_i and α_j.
    #[arg(long, default_value = "-2.5:2.5", allow_hyphen_values = true)]
    pub range: String,
    /// Resolution: N, or NXxNY.
    #[arg(long, default_value = "512")]
    pub res: String,
    /// Slice value of a non-commanded joint: `a3=0.2` or an affine expression
    /// of the commanded angles, `a2=0.5*a1+0.5*a3-0.01`. Repeatable; others are 0.
    #[arg(long = "set", value_name = "aK=EXPR")]
    pub set: Vec<String>,
    /// Display scaling v -> atan(k v)/k.
    #[arg(long, value_name = "K")]
    pub arctan: Option<f64>,
    /// Link length R.
    #[arg(long, default_value_t = 1.0)]
    pub link_length: f64,
    /// GPU precision: f32, or f64 where the adapter has SHADER_F64.
    #[arg(long, default_value = "f32", value_parser = ["f32", "f64"])]
    pub precision: String,
    /// Evaluate on the CPU (f64 reference, all cores) instead of the GPU.
    #[arg(long)]
    pub cpu: bool,
    /// GPU backend: vulkan, gl or auto (default: WGPU_BACKEND, else auto).
    #[arg(long, env = "WGPU_BACKEND", default_value = "auto")]
    pub backend: String,
    /// GPU memory budget for one dispatch, MiB; larger grids run in tiles.
    /// Small tiles stay in cache on software adapters: on lavapipe a 2048²
    /// grid computed in 0.26–0.35 s with 4–8 MiB tiles and 0.67 s in one
    /// 256 MiB dispatch.
    #[arg(long, default_value_t = 8)]
    pub memory_budget_mib: u64,
    /// Refuse to tile: a grid over the budget is an error.
    #[arg(long)]
    pub no_tiling: bool,
    /// Write the values as a NumPy .npy array (shape (ny, nx) or (ny, nx, 2)).
    #[arg(long, value_name = "FILE")]
    pub npy: Option<PathBuf>,
    /// Write the figure as a PNG: one panel per component, side by side.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Write the same figure as SVG (vector lines, real text).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Number of contour levels drawn over each heat map.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub contours: usize,
    /// Draw the A_* / J_* vector components as arrows.
    #[arg(long)]
    pub quiver: bool,
    /// A sinusoidal gait loop offset1,amp1,offset2,amp2,phase (radians;
    /// expressions such as pi/2 allowed): α_i = o1 + a1 sin t, α_j = o2 + a2 sin(t + phase).
    #[arg(
        long = "loop",
        value_name = "O1,A1,O2,A2,PHASE",
        allow_hyphen_values = true
    )]
    pub gait_loop: Option<String>,
    /// Colormap of the heat maps (rdbu, rdylbu, spectral, piyg, prgn, puor,
    /// brbg, viridis, plasma, inferno, magma, cividis); default: rdbu for
    /// signed fields, viridis otherwise.
    #[arg(long, value_name = "NAME")]
    pub colormap: Option<String>,
    /// Device pixels per figure pixel (2 for high-DPI output).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f32,
    /// Print the adapter.
    #[arg(long, short)]
    pub verbose: bool,
    /// Print stage times.
    #[arg(long)]
    pub timing: bool,
}

/// The checked configuration of one `field` run.
#[derive(Debug, Clone)]
pub struct Config {
    /// The grid.
    pub grid: ShapeGrid,
    /// Components, in order.
    pub components: Vec<Component>,
    /// Display scaling.
    pub arctan: Option<Arctan>,
    /// CPU or GPU precision.
    pub engine: Engine,
    /// GPU memory budget per dispatch, bytes.
    pub budget_bytes: u64,
    /// Whether tiling is allowed.
    pub tiling: bool,
    /// `.npy` target, if any.
    pub npy: Option<PathBuf>,
    /// PNG target, if any.
    pub png: Option<PathBuf>,
    /// SVG target, if any.
    pub svg: Option<PathBuf>,
    /// What the figure draws.
    pub figure: FieldPanelOptions,
    /// Figure scale.
    pub scale: f32,
    /// Backend for rendering (also used by the GPU engine).
    pub backend: Backend,
}

/// Largest figure side in device pixels that `--scale` may ask for.
const MAX_FIGURE_PX: f32 = 8192.0;

/// Parses `--loop o1,a1,o2,a2,phase` (each an expression, radians).
///
/// # Errors
/// A [`super::UsageError`] naming the bad part.
pub fn parse_loop(s: &str) -> Result<Vec<[f64; 2]>> {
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
    Ok(sinusoid_loop(v[0], v[1], v[2], v[3], v[4], 240))
}

/// Where the field is evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Engine {
    /// CPU reference, f64.
    Cpu,
    /// GPU compute pass.
    Gpu {
        /// Backend.
        backend: Backend,
        /// Precision.
        precision: Precision,
    },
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
pub fn parse_range(s: &str) -> Result<((f64, f64), (f64, f64))> {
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
pub fn parse_res(s: &str) -> Result<(usize, usize)> {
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

/// Parses `i,j`.
pub fn parse_commanded(snake: &Snake, s: &str) -> Result<Commanded> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| usage(format!("--commanded '{s}' must be two joints i,j")))?;
    let p = |t: &str| -> Result<usize> {
        let t = t.trim();
        t.strip_prefix('a')
            .unwrap_or(t)
            .parse()
            .map_err(|_| usage(format!("--commanded '{s}': '{t}' is not a joint number")))
    };
    Commanded::new(snake, p(a)?, p(b)?).map_err(usage)
}

/// Largest grid, in points per axis, accepted at all (beyond it the host
/// copy alone would not fit this kind of machine).
const MAX_AXIS_POINTS: usize = 32_768;

impl Args {
    /// Validates everything before any work starts.
    ///
    /// # Errors
    /// A [`super::UsageError`] naming the first problem.
    pub fn to_config(&self) -> Result<Config> {
        let snake = Snake::new(self.links, self.link_length).map_err(usage)?;
        let commanded = parse_commanded(&snake, &self.commanded)?;
        let ((xlo, xhi), (ylo, yhi)) = parse_range(&self.range)?;
        let (nx, ny) = parse_res(&self.res)?;
        if nx > MAX_AXIS_POINTS || ny > MAX_AXIS_POINTS {
            return Err(usage(format!(
                "resolution {nx}x{ny} is over the limit of {MAX_AXIS_POINTS} points per axis"
            )));
        }
        let x = Axis::new(xlo, xhi, nx).map_err(usage)?;
        let y = Axis::new(ylo, yhi, ny).map_err(usage)?;
        let mut grid = ShapeGrid::new(snake, commanded, x, y);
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
        let components = self
            .component
            .split(',')
            .map(|c| {
                let c = Component::parse(c.trim()).map_err(usage)?;
                grid.check_component(c).map_err(usage)?;
                Ok(c)
            })
            .collect::<Result<Vec<_>>>()?;
        let arctan = match self.arctan {
            None => None,
            Some(k) if k.is_finite() && k > 0.0 => Some(Arctan(k)),
            Some(k) => {
                return Err(usage(format!(
                    "--arctan must be a positive number, got {k}"
                )))
            }
        };
        let precision = if self.precision == "f64" {
            Precision::F64
        } else {
            Precision::F32
        };
        let backend = Backend::parse(&self.backend).map_err(usage)?;
        let engine = if self.cpu {
            Engine::Cpu
        } else {
            Engine::Gpu { backend, precision }
        };
        let colormap = self
            .colormap
            .as_deref()
            .map(Colormap::parse)
            .transpose()
            .map_err(usage)?;
        let gait_loop = self.gait_loop.as_deref().map(parse_loop).transpose()?;
        if self.quiver && !components.iter().any(|c| c.channels() == 2) {
            return Err(usage(
                "--quiver draws vector components (A_x, A_y, A_theta, J_k); none was asked for",
            ));
        }
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(usage(format!(
                "--scale must be a positive number, got {}",
                self.scale
            )));
        }
        let widest = 550.0 * components.len() as f32 * self.scale;
        if widest > MAX_FIGURE_PX || 470.0 * self.scale > MAX_FIGURE_PX {
            return Err(usage(format!(
                "--scale {} with {} panels makes a figure over {MAX_FIGURE_PX} px wide",
                self.scale,
                components.len()
            )));
        }
        if self.memory_budget_mib == 0 {
            return Err(usage("--memory-budget-mib must be at least 1"));
        }
        let budget_bytes = self.memory_budget_mib << 20;
        let config = Config {
            grid,
            components,
            arctan,
            engine,
            budget_bytes,
            tiling: !self.no_tiling,
            npy: self.npy.clone(),
            png: self.png.clone(),
            svg: self.svg.clone(),
            figure: FieldPanelOptions {
                contours: self.contours,
                quiver: self.quiver,
                gait_loop,
                colormap,
            },
            scale: self.scale,
            backend,
        };
        if let Engine::Gpu { precision, .. } = engine {
            for &c in &config.components {
                let need = gpu::field_pass::bytes_needed(config.grid.points(), c, precision);
                if !config.tiling && need > budget_bytes {
                    return Err(usage(field::FieldError::OverBudget {
                        nx,
                        ny,
                        need_mib: need.div_ceil(1 << 20),
                        budget_mib: self.memory_budget_mib,
                    }));
                }
            }
        }
        Ok(config)
    }
}

/// Default output path `out/field_<component>.<ext>` when no output flag is given.
fn default_path(c: Component, ext: &str) -> PathBuf {
    PathBuf::from("out").join(format!("field_{}.{ext}", c.name()))
}

/// The path for component `c` when several components share one flag:
/// `name.npy` becomes `name_dA_x.npy`.
fn per_component(path: &std::path::Path, c: Component, many: bool) -> PathBuf {
    if !many {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}_{}.{ext}", c.name()))
}

/// `.npy` bytes of a field: float32 or float64 as computed, shape (ny, nx)
/// or (ny, nx, 2). Masked points are written as 0 (the mask is not NaN:
/// write `det` beside it to see where the system is singular).
///
/// # Errors
/// Encoder failures.
pub fn npy_bytes(f: &Field) -> Result<Vec<u8>> {
    let mut shape = vec![f.ny() as u64, f.nx() as u64];
    if f.channels() == 2 {
        shape.push(2);
    }
    match &f.values {
        Values::F32(v) => output::encode_npy(&shape, v),
        Values::F64(v) => output::encode_npy(&shape, v),
    }
}

/// The figure of `fields` (one panel each) with the run's provenance.
#[must_use]
pub fn figure_of(fields: &[Field], cfg: &Config) -> crate::figure::Figure {
    let mut fig = field_figure(fields, &cfg.figure).scale(cfg.scale);
    fig = fig.meta("Comment", output::command_line());
    let names: Vec<String> = fields.iter().map(|f| f.component.name()).collect();
    fig.meta("Component", names.join(","))
}

/// Runs `snakephase field`.
///
/// # Errors
/// Bad input as [`super::UsageError`]; GPU and I/O failures otherwise.
#[allow(clippy::too_many_lines)]
pub fn run(args: Args) -> Result<()> {
    let t0 = Instant::now();
    let cfg = args.to_config()?;
    let mut timing = Vec::new();
    let no_output = cfg.npy.is_none() && cfg.png.is_none() && cfg.svg.is_none();
    let want_png = cfg.png.is_some() || no_output;
    let mut ctx: Option<gpu::Context> = None;
    let fields = match cfg.engine {
        Engine::Cpu => {
            let t = Instant::now();
            let f = cfg
                .components
                .iter()
                .map(|&c| field::cpu::evaluate(&cfg.grid, c, cfg.arctan).map_err(usage))
                .collect::<Result<Vec<_>>>()?;
            timing.push(("compute (cpu)", t.elapsed()));
            f
        }
        Engine::Gpu { backend, precision } => {
            let t = Instant::now();
            let c = gpu::Context::new(backend)?;
            timing.push(("adapter init", t.elapsed()));
            if args.verbose {
                eprintln!("{}", c.describe());
            }
            if precision == Precision::F64 && !c.has_f64() {
                return Err(usage(gpu::GpuError::NoF64 {
                    adapter: c.info.name.clone(),
                }));
            }
            let t = Instant::now();
            let pass = gpu::field_pass::FieldPass::new(&c, precision, cfg.grid.snake.links())?;
            timing.push(("pipeline", t.elapsed()));
            let t = Instant::now();
            let mut out = Vec::new();
            for &comp in &cfg.components {
                let f = pass.evaluate(&c, &cfg.grid, comp, cfg.arctan, cfg.budget_bytes)?;
                out.push(f);
            }
            timing.push(("compute", t.elapsed()));
            ctx = Some(c);
            out
        }
    };
    let many = fields.len() > 1;
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let t = Instant::now();
    for f in &fields {
        if let Some(p) = &cfg.npy {
            files.push((per_component(p, f.component, many), npy_bytes(f)?));
        }
        if no_output {
            files.push((default_path(f.component, "npy"), npy_bytes(f)?));
        }
    }
    let npy_time = t.elapsed();
    // The figure (contours, quiver, colour ranges) only when one is written.
    let figure = if want_png || cfg.svg.is_some() {
        let t = Instant::now();
        let f = figure_of(&fields, &cfg);
        timing.push(("figure", t.elapsed()));
        Some(f)
    } else {
        None
    };
    if let (true, Some(figure)) = (want_png, &figure) {
        // One adapter/context per process: reuse the compute one.
        let c = match ctx.take() {
            Some(c) => c,
            None => {
                let t = Instant::now();
                let c = gpu::Context::new(cfg.backend)?;
                timing.push(("adapter init", t.elapsed()));
                c
            }
        };
        let (img, times) = crate::render::render_rgba_timed(&c, figure)?;
        timing.push((
            "layout",
            std::time::Duration::from_secs_f64(times.layout_secs),
        ));
        timing.push((
            "render",
            std::time::Duration::from_secs_f64(times.render_secs),
        ));
        timing.push((
            "readback",
            std::time::Duration::from_secs_f64(times.readback_secs),
        ));
        let t = Instant::now();
        let bytes = crate::render::encode(figure, &img)?;
        let path = match &cfg.png {
            Some(p) => p.clone(),
            None => {
                let names: Vec<String> = fields.iter().map(|f| f.component.name()).collect();
                PathBuf::from("out").join(format!("field_{}.png", names.join("_")))
            }
        };
        files.push((path, bytes));
        timing.push(("encode", t.elapsed() + npy_time));
    }
    if let (Some(p), Some(figure)) = (&cfg.svg, &figure) {
        let t = Instant::now();
        files.push((p.clone(), crate::render::svg::to_svg(figure).into_bytes()));
        timing.push(("svg", t.elapsed()));
    }
    let t = Instant::now();
    for (p, bytes) in &files {
        output::write_atomic(p, bytes).with_context(|| format!("writing {}", p.display()))?;
        if args.verbose {
            eprintln!("wrote {}", p.display());
        }
    }
    timing.push(("write", t.elapsed()));
    for f in &fields {
        if f.valid_fraction() < 1.0 && args.verbose {
            eprintln!(
                "{}: {:.2}% of points masked (singular or not finite)",
                f.component.name(),
                100.0 * (1.0 - f.valid_fraction())
            );
        }
    }
    if args.timing {
        for (stage, d) in &timing {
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
