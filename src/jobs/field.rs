//! Shape-space fields: evaluation on the CPU (f64 reference) or the GPU
//! (one field pass reused for every component, tiled to a memory budget),
//! then the `.npy` arrays and the figure (PNG and/or SVG) of a `field` run.
//! The figure catalogue evaluates its maps through [`FieldJob::evaluate_gpu`]
//! on its own context.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context as _, Result};

use super::loops::{loop_numbers, GaitLoop, LoopNumbers};
use super::{InputError, Stages};
use crate::export::{self, OutputError, OutputKind, OutputSet};
use crate::field::{self, Arctan, Component, Field, FieldError, Precision, ShapeGrid};
use crate::figure::Figure;
use crate::figure::{Layer, Legend, Polyline, Rgba};
use crate::figures::kit::fields::{field_figure, FieldPanelOptions};
use crate::figures::kit::run::caption_panel;
use crate::gpu::{self, Backend, Context};

/// Where a field is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// CPU reference, f64, all cores.
    Cpu,
    /// GPU compute pass at this precision.
    Gpu(Precision),
}

/// What to evaluate: components over a grid.
#[derive(Debug, Clone)]
pub struct FieldJob {
    /// The grid of commanded angles (rad) and the slice of the others.
    pub grid: ShapeGrid,
    /// Components, in order.
    pub components: Vec<Component>,
    /// Display scaling v -> atan(k v)/k, if any.
    pub arctan: Option<Arctan>,
    /// CPU or GPU.
    pub engine: Engine,
    /// GPU memory budget of one dispatch, bytes; larger grids run in tiles.
    pub budget_bytes: u64,
}

impl FieldJob {
    /// A GPU job with no display scaling.
    #[must_use]
    pub fn gpu(
        grid: ShapeGrid,
        components: Vec<Component>,
        precision: Precision,
        budget_bytes: u64,
    ) -> Self {
        Self {
            grid,
            components,
            arctan: None,
            engine: Engine::Gpu(precision),
            budget_bytes,
        }
    }

    /// Checks that every component fits the budget in one dispatch, for runs
    /// that refuse to tile. CPU jobs always fit.
    ///
    /// # Errors
    /// [`FieldError::OverBudget`] for the first component that does not.
    pub fn check_untiled(&self) -> Result<(), FieldError> {
        let Engine::Gpu(precision) = self.engine else {
            return Ok(());
        };
        for &c in &self.components {
            let need = gpu::field_pass::bytes_needed(self.grid.points(), c, precision);
            if need > self.budget_bytes {
                return Err(FieldError::OverBudget {
                    nx: self.grid.x.n,
                    ny: self.grid.y.n,
                    need_mib: need.div_ceil(1 << 20),
                    budget_mib: self.budget_bytes >> 20,
                });
            }
        }
        Ok(())
    }

    /// Evaluates every component on the CPU in f64.
    ///
    /// # Errors
    /// A component the grid cannot give.
    pub fn evaluate_cpu(&self) -> Result<Vec<Field>, FieldError> {
        self.components
            .iter()
            .map(|&c| field::cpu::evaluate(&self.grid, c, self.arctan))
            .collect()
    }

    /// Evaluates every component on `ctx` with one field pass at `precision`
    /// (whatever [`Self::engine`] says), in tiles of [`Self::budget_bytes`].
    ///
    /// # Errors
    /// [`InputError`] when f64 is asked of an adapter without it; GPU failures.
    pub fn evaluate_gpu(&self, ctx: &Context, precision: Precision) -> Result<Vec<Field>> {
        self.evaluate_gpu_timed(ctx, precision, &mut Stages::default())
    }

    fn evaluate_gpu_timed(
        &self,
        ctx: &Context,
        precision: Precision,
        stages: &mut Stages,
    ) -> Result<Vec<Field>> {
        if precision == Precision::F64 && !ctx.has_f64() {
            return Err(InputError::of(gpu::GpuError::NoF64 {
                adapter: ctx.info.name.clone(),
            }));
        }
        let t = Instant::now();
        let pass = gpu::field_pass::FieldPass::new(ctx, precision, self.grid.snake.links())?;
        stages.push("pipeline", t.elapsed());
        let t = Instant::now();
        let fields = self
            .components
            .iter()
            .map(|&c| pass.evaluate(ctx, &self.grid, c, self.arctan, self.budget_bytes))
            .collect::<Result<Vec<_>, _>>()?;
        stages.push("compute", t.elapsed());
        Ok(fields)
    }
}

/// The files of a `field` run. With none of `npy`, `png`, `svg` given the
/// run writes `out/field_<component>.npy` for each component and
/// `out/field_<components>.png`.
#[derive(Debug, Clone, Default)]
pub struct FieldOutputs {
    /// `.npy` target; with several components `name.npy` becomes `name_<component>.npy`.
    pub npy: Option<PathBuf>,
    /// PNG target of the figure.
    pub png: Option<PathBuf>,
    /// SVG target of the same figure.
    pub svg: Option<PathBuf>,
    /// What the figure draws.
    pub figure: FieldPanelOptions,
    /// Device pixels per figure pixel.
    pub scale: f32,
    /// Closed loops drawn over every panel (with a legend) and measured.
    pub loops: Vec<GaitLoop>,
    /// JSON file of the loops' numbers ([`LoopNumbers::to_json`]).
    pub summary: Option<PathBuf>,
}

impl FieldOutputs {
    fn none_given(&self) -> bool {
        self.npy.is_none() && self.png.is_none() && self.svg.is_none() && self.summary.is_none()
    }

    /// Checks every file a run with `components` will write, before any
    /// work: file names, folders, extensions (.npy, .png, .svg), and that no
    /// two outputs name the same file.
    ///
    /// # Errors
    /// [`export::OutputError`] (bad input).
    pub fn plan(&self, components: &[Component]) -> Result<OutputSet, OutputError> {
        const NPY: OutputKind = OutputKind::new("--npy", "npy");
        const PNG: OutputKind = OutputKind::new("--png", "png");
        const SVG: OutputKind = OutputKind::new("--svg", "svg");
        let mut set = OutputSet::new();
        let many = components.len() > 1;
        for &c in components {
            if let Some(p) = &self.npy {
                set.plan(&per_component(p, c, many), NPY)?;
            }
            if self.none_given() {
                set.plan(&default_path(&format!("field_{}.npy", c.name())), NPY)?;
            }
        }
        if let Some(p) = &self.png {
            set.plan(p, PNG)?;
        } else if self.none_given() {
            set.plan(&default_png(components), PNG)?;
        }
        if let Some(p) = &self.svg {
            set.plan(p, SVG)?;
        }
        if let Some(p) = &self.summary {
            set.plan(p, OutputKind::any("--summary"))?;
        }
        Ok(set)
    }
}

/// Where a run that names no output writes.
fn default_path(name: &str) -> PathBuf {
    PathBuf::from("out").join(name)
}

/// The PNG a run that names no output writes.
fn default_png(components: &[Component]) -> PathBuf {
    let names: Vec<String> = components.iter().map(|c| c.name()).collect();
    default_path(&format!("field_{}.png", names.join("_")))
}

/// What a `field` run did.
#[derive(Debug)]
pub struct FieldReport {
    /// The evaluated fields, in component order.
    pub fields: Vec<Field>,
    /// The adapter the fields were computed on, described (GPU engine only).
    pub adapter: Option<String>,
    /// The files written, in order.
    pub written: Vec<PathBuf>,
    /// Stage times.
    pub stages: Stages,
    /// The numbers of every overlaid loop.
    pub loops: Vec<LoopNumbers>,
}

/// Colours of overlaid loops, in order.
const LOOP_COLOURS: [Rgba; 4] = [
    Rgba::BLACK,
    Rgba::rgb(230, 120, 0),
    Rgba::rgb(0, 150, 70),
    Rgba::rgb(140, 60, 170),
];

/// The figure of `fields` (one panel each) with the run's provenance
/// (command line and component names as metadata); every loop over every
/// panel with a legend entry, and under the panels a caption line per loop.
#[must_use]
pub fn figure_of(
    fields: &[Field],
    options: &FieldPanelOptions,
    scale: f32,
    loops: &[(GaitLoop, LoopNumbers)],
) -> Figure {
    let mut fig = field_figure(fields, options)
        .scale(scale)
        .meta("Comment", export::command_line());
    if !loops.is_empty() {
        for panel in &mut fig.panels {
            for (k, (lp, _)) in loops.iter().enumerate() {
                panel.layers.push(Layer::Polyline(
                    Polyline::new(lp.points.clone())
                        .color(LOOP_COLOURS[k % LOOP_COLOURS.len()])
                        .width(2.2)
                        .arrows(3)
                        .start_marker()
                        .label(lp.label.clone()),
                ));
            }
            panel.legend = Some(Legend::UpperLeft);
        }
        // Caption rows under the panels (the figure keeps its size): one
        // line per loop.
        let rows = 16;
        let cols = fig.grid.1;
        let lines: Vec<String> = loops.iter().map(|(_, n)| n.caption()).collect();
        let need = 20.0 * lines.len() as f64 + 12.0;
        let caption_rows =
            ((need * rows as f64 / f64::from(fig.height)).ceil() as usize).clamp(1, rows / 2);
        fig.grid = (rows, cols);
        for p in &mut fig.panels {
            p.span = (rows - caption_rows, 1);
        }
        let font = fig.font_size;
        fig = fig.panel(
            caption_panel(&lines, font)
                .at(rows - caption_rows, 0)
                .span(caption_rows, cols),
        );
    }
    let names: Vec<String> = fields.iter().map(|f| f.component.name()).collect();
    fig.meta("Component", names.join(","))
}

/// The path for component `c` when several components share one flag:
/// `name.npy` becomes `name_dA_x.npy`.
fn per_component(path: &Path, c: Component, many: bool) -> PathBuf {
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

/// Runs a `field` job: evaluates, builds the figure when one is written,
/// renders and encodes it, and writes every file atomically. A GPU context
/// is made on `backend` only when the engine or the PNG needs one and `ctx`
/// is `None`; one context serves both compute and rendering.
///
/// # Errors
/// [`InputError`] for an adapter without f64 or a component the grid cannot
/// give; GPU, render and I/O failures.
pub fn run(
    job: &FieldJob,
    outputs: &FieldOutputs,
    backend: Backend,
    ctx: Option<&Context>,
) -> Result<FieldReport> {
    let mut stages = Stages::default();
    let mut set = outputs.plan(&job.components).map_err(InputError::of)?;
    let mut own: Option<Context> = None;
    let mut adapter = None;
    let fields = match job.engine {
        Engine::Cpu => {
            let t = Instant::now();
            let f = job.evaluate_cpu().map_err(InputError::of)?;
            stages.push("compute (cpu)", t.elapsed());
            f
        }
        Engine::Gpu(precision) => {
            let c = context(ctx, &mut own, backend, &mut stages)?;
            adapter = Some(c.describe());
            job.evaluate_gpu_timed(c, precision, &mut stages)?
        }
    };
    let t = Instant::now();
    let numbers = measure_loops(&job.grid, &fields, &outputs.loops)?;
    if !outputs.loops.is_empty() {
        stages.push("loops", t.elapsed());
    }
    let mut files = encode_outputs(
        &fields,
        outputs,
        &numbers,
        |stages| context(ctx, &mut own, backend, stages),
        &mut stages,
    )?;
    if let Some(p) = &outputs.summary {
        // The adapter that computed or drew the fields, where one did.
        let prov = ctx
            .or(own.as_ref())
            .map_or_else(export::Provenance::build, Context::provenance);
        let v: Vec<serde_json::Value> = numbers.iter().map(|(_, n)| n.to_json()).collect();
        let doc = serde_json::json!({
            "components": job.components.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "grid": {"x": [job.grid.x.lo, job.grid.x.hi, job.grid.x.n], "y": [job.grid.y.lo, job.grid.y.hi, job.grid.y.n]},
            "loops": v,
            "command_line": export::command_line(),
            "provenance": prov.with_precision(export::precision_of(&fields)).to_json(),
        });
        let bytes = serde_json::to_vec_pretty(&doc).context("encoding the summary")?;
        files.push((p.clone(), bytes));
    }
    let t = Instant::now();
    for (p, bytes) in files {
        set.stage(&p, &bytes)?;
    }
    let written = set.commit()?;
    stages.push("write", t.elapsed());
    Ok(FieldReport {
        fields,
        adapter,
        written,
        stages,
        loops: numbers.into_iter().map(|(_, n)| n).collect(),
    })
}

/// The given context, or one made (once) on `backend` and kept in `own`.
fn context<'a>(
    given: Option<&'a Context>,
    own: &'a mut Option<Context>,
    backend: Backend,
    stages: &mut Stages,
) -> Result<&'a Context> {
    if let Some(c) = given {
        return Ok(c);
    }
    if own.is_none() {
        let t = Instant::now();
        let c = Context::new(backend)?;
        stages.push("adapter init", t.elapsed());
        *own = Some(c);
    }
    own.as_ref().context("GPU context")
}

/// The bytes of every output file, in write order: `.npy` arrays, the PNG,
/// the SVG. `ctx` supplies the render context when a PNG is written.
fn encode_outputs<'c>(
    fields: &[Field],
    outputs: &FieldOutputs,
    loops: &[(GaitLoop, LoopNumbers)],
    ctx: impl FnOnce(&mut Stages) -> Result<&'c Context>,
    stages: &mut Stages,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let none_given = outputs.none_given();
    let want_png = outputs.png.is_some() || none_given;
    let many = fields.len() > 1;
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let t = Instant::now();
    for f in fields {
        if let Some(p) = &outputs.npy {
            files.push((per_component(p, f.component, many), export::field_npy(f)?));
        }
        if none_given {
            let p = default_path(&format!("field_{}.npy", f.component.name()));
            files.push((p, export::field_npy(f)?));
        }
    }
    let npy_time = t.elapsed();
    if !want_png && outputs.svg.is_none() {
        return Ok(files);
    }
    // The figure (contours, quiver, colour ranges) only when one is written.
    let t = Instant::now();
    let figure = figure_of(fields, &outputs.figure, outputs.scale, loops);
    stages.push("figure", t.elapsed());
    if want_png {
        let c = ctx(stages)?;
        let (img, times) = crate::render::render_rgba_timed(c, &figure)?;
        stages.push_secs("layout", times.layout_secs);
        stages.push_secs("render", times.render_secs);
        stages.push_secs("readback", times.readback_secs);
        let t = Instant::now();
        let prov = c.provenance().with_precision(export::precision_of(fields));
        let bytes = crate::render::encode_with(&figure, &img, &prov)?;
        let path = outputs.png.clone().unwrap_or_else(|| {
            let components: Vec<Component> = fields.iter().map(|f| f.component).collect();
            default_png(&components)
        });
        files.push((path, bytes));
        stages.push("encode", t.elapsed() + npy_time);
    }
    if let Some(p) = &outputs.svg {
        let t = Instant::now();
        files.push((p.clone(), crate::render::svg::to_svg(&figure).into_bytes()));
        stages.push("svg", t.elapsed());
    }
    Ok(files)
}

/// The numbers of every loop on `grid` (the det field is evaluated on the
/// CPU once when a curl component needs Stokes values).
///
/// # Errors
/// [`InputError`] when the det field cannot be evaluated.
fn measure_loops(
    grid: &ShapeGrid,
    fields: &[Field],
    loops: &[GaitLoop],
) -> Result<Vec<(GaitLoop, LoopNumbers)>> {
    if loops.is_empty() {
        return Ok(Vec::new());
    }
    let curl = fields
        .iter()
        .any(|f| matches!(f.component, Component::DA(_) | Component::DJ(_)));
    let det = if curl {
        Some(field::cpu::evaluate(grid, Component::Det, None).map_err(InputError::of)?)
    } else {
        None
    };
    // Stokes values integrate the field's values, never a display scaling.
    let raw: Vec<Field> = fields
        .iter()
        .map(|f| match f.arctan {
            Some(_) => field::cpu::evaluate(grid, f.component, None).map_err(InputError::of),
            None => Ok(f.clone()),
        })
        .collect::<Result<_>>()?;
    Ok(loops
        .iter()
        .map(|lp| (lp.clone(), loop_numbers(grid, &raw, det.as_ref(), lp)))
        .collect())
}
