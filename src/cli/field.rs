//! `snakephase field`: evaluate shape-space fields over a grid and write them
//! as `.npy` arrays and PNG heat maps.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};

use super::usage;
use crate::field::{self, Arctan, Axis, Component, Field, Precision, ShapeGrid, Slice, Values};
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
    #[arg(long, default_value_t = 256)]
    pub memory_budget_mib: u64,
    /// Refuse to tile: a grid over the budget is an error.
    #[arg(long)]
    pub no_tiling: bool,
    /// Write the values as a NumPy .npy array (shape (ny, nx) or (ny, nx, 2)).
    #[arg(long, value_name = "FILE")]
    pub npy: Option<PathBuf>,
    /// Write a colour-mapped heat map PNG.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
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
        let engine = if self.cpu {
            Engine::Cpu
        } else {
            Engine::Gpu {
                backend: Backend::parse(&self.backend).map_err(usage)?,
                precision,
            }
        };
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

/// A plain heat map of channel 0: diverging ColorBrewer RdBu, centred at 0,
/// symmetric about the largest |value|, row 0 at the bottom (α_j grows
/// upward), masked points grey.
#[must_use]
pub fn heatmap_rgba(f: &Field) -> Vec<u8> {
    let (nx, ny) = (f.nx(), f.ny());
    let vmax = f
        .range(0)
        .map(|(lo, hi)| lo.abs().max(hi.abs()))
        .filter(|v| *v > 0.0)
        .unwrap_or(1.0);
    let mut rgba = vec![0u8; nx * ny * 4];
    for iy in 0..ny {
        let row = ny - 1 - iy;
        for ix in 0..nx {
            let px = &mut rgba[(row * nx + ix) * 4..][..4];
            match f.get(ix, iy, 0) {
                Some(v) => {
                    let t = 0.5 - 0.5 * (v / vmax).clamp(-1.0, 1.0);
                    let c = colorous::RED_BLUE.eval_continuous(t);
                    px.copy_from_slice(&[c.r, c.g, c.b, 255]);
                }
                None => px.copy_from_slice(&[160, 160, 160, 255]),
            }
        }
    }
    rgba
}

/// Runs `snakephase field`.
///
/// # Errors
/// Bad input as [`super::UsageError`]; GPU and I/O failures otherwise.
pub fn run(args: Args) -> Result<()> {
    let t0 = Instant::now();
    let cfg = args.to_config()?;
    let mut timing = Vec::new();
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
            let ctx = gpu::Context::new(backend)?;
            timing.push(("adapter init", t.elapsed()));
            if args.verbose {
                eprintln!("{}", ctx.describe());
            }
            if precision == Precision::F64 && !ctx.has_f64() {
                return Err(usage(gpu::GpuError::NoF64 {
                    adapter: ctx.info.name.clone(),
                }));
            }
            let t = Instant::now();
            let pass = gpu::field_pass::FieldPass::new(&ctx, precision, cfg.grid.snake.links())?;
            timing.push(("pipeline", t.elapsed()));
            let mut out = Vec::new();
            for &c in &cfg.components {
                let f = pass.evaluate(&ctx, &cfg.grid, c, cfg.arctan, cfg.budget_bytes)?;
                out.push(f);
            }
            timing.push(("compute + readback", t.elapsed()));
            out
        }
    };
    let t = Instant::now();
    let many = fields.len() > 1;
    let no_output = cfg.npy.is_none() && cfg.png.is_none();
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    for f in &fields {
        if let Some(p) = &cfg.npy {
            files.push((per_component(p, f.component, many), npy_bytes(f)?));
        }
        let png_path = match (&cfg.png, no_output) {
            (Some(p), _) => Some(per_component(p, f.component, many)),
            (None, true) => Some(default_path(f.component, "png")),
            _ => None,
        };
        if no_output {
            files.push((default_path(f.component, "npy"), npy_bytes(f)?));
        }
        if let Some(p) = png_path {
            let bytes = output::encode_png(
                f.nx() as u32,
                f.ny() as u32,
                &heatmap_rgba(f),
                &[
                    ("Comment", output::command_line()),
                    ("Component", f.component.name()),
                ],
            )?;
            files.push((p, bytes));
        }
    }
    timing.push(("encode", t.elapsed()));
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
