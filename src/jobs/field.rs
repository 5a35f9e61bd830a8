//! Shape-space fields: evaluation on the CPU (f64 reference) or the GPU
//! (one field pass reused for every component, tiled to a memory budget),
//! then the `.npy` arrays and the figure (PNG and/or SVG) of a `field` run.
//! The figure catalogue evaluates its maps through [`FieldJob::evaluate_gpu`]
//! on its own context.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context as _, Result};

use super::{InputError, Stages};
use snakephase::analysis::loops::{loop_numbers, GaitLoop, LoopNumbers};
use snakephase::engine::{Engine, FieldJob};
use snakephase::export::{self, OutputError, OutputKind, OutputSet};
use snakephase::field::{self, Arctan, Component, Field, Precision, ShapeGrid, Values};
use snakephase::figure::Figure;
use snakephase::figure::{Layer, Legend, MarkerShape, Markers, Polyline, Rgba};
use snakephase::gpu::{Backend, Context};
use snakephase::plots::fields::{
    angle_units, field_figure, with_colour_limits, ColourLimits, FieldPanelOptions,
};
use snakephase::plots::labels::joint_label;
use snakephase::plots::run::{caption_panel, fit_caption};

/// The files of a `field` run. With none of `npy`, `png`, `svg` given the
/// run writes `out/field_<component>.npy` for each component and
/// `out/field_<components>.png`.
#[derive(Debug, Clone, Default)]
pub(crate) struct FieldOutputs {
    /// `.npy` target of the field's values (never a display scaling); with
    /// several components `name.npy` becomes `name_<component>.npy`. Each
    /// array comes with `name_mask.npy` (uint8, 1 = valid; masked values
    /// are stored as 0) and the sidecar `name.json` ([`sidecar_json`]).
    pub(crate) npy: Option<PathBuf>,
    /// `.npy` target of the displayed values atan(k v)/k (needs an
    /// arctan scaling), named, masked and described as [`Self::npy`].
    pub(crate) npy_scaled: Option<PathBuf>,
    /// PNG target of the figure.
    pub(crate) png: Option<PathBuf>,
    /// SVG target of the same figure.
    pub(crate) svg: Option<PathBuf>,
    /// What the figure draws.
    pub(crate) figure: FieldPanelOptions,
    /// Colour limits of the heat maps: [`figure_of`] uses robust limits
    /// (1st–99th percentiles) for fields shown without a display scaling.
    pub(crate) limits: ColourLimits,
    /// Device pixels per figure pixel.
    pub(crate) scale: f32,
    /// Closed loops drawn over every panel (with a legend) and measured.
    pub(crate) loops: Vec<GaitLoop>,
    /// JSON file of the loops' numbers ([`LoopNumbers::to_json`]).
    pub(crate) summary: Option<PathBuf>,
}

impl FieldOutputs {
    /// Whether a PNG is written: asked for, or the default when no output
    /// is named.
    fn wants_png(&self) -> bool {
        self.png.is_some() || self.none_given()
    }

    fn none_given(&self) -> bool {
        self.npy.is_none()
            && self.npy_scaled.is_none()
            && self.png.is_none()
            && self.svg.is_none()
            && self.summary.is_none()
    }

    /// The value arrays of component `c` (several components: `many`), each
    /// with whether it holds the display scaling.
    fn arrays_of(&self, c: Component, many: bool) -> Vec<(PathBuf, bool)> {
        let mut out = Vec::new();
        if let Some(p) = &self.npy {
            out.push((per_component(p, c, many), false));
        }
        if let Some(p) = &self.npy_scaled {
            out.push((per_component(p, c, many), true));
        }
        if self.none_given() {
            out.push((default_path(&format!("field_{}.npy", c.name())), false));
        }
        out
    }

    /// Checks every file a run with `components` will write, before any
    /// work: file names, folders, extensions (.npy, .png, .svg), and that no
    /// two outputs name the same file.
    ///
    /// # Errors
    /// [`export::OutputError`] (bad input).
    pub(crate) fn plan(&self, components: &[Component]) -> Result<OutputSet, OutputError> {
        const NPY: OutputKind = OutputKind::new("--npy", "npy");
        const NPY_SCALED: OutputKind = OutputKind::new("--npy-scaled", "npy");
        const PNG: OutputKind = OutputKind::new("--png", "png");
        const SVG: OutputKind = OutputKind::new("--svg", "svg");
        let mut set = OutputSet::new();
        let many = components.len() > 1;
        for &c in components {
            for (p, scaled) in self.arrays_of(c, many) {
                let kind = if scaled { NPY_SCALED } else { NPY };
                let [values, mask, sidecar] = array_files(&p);
                set.plan(&values, kind)?;
                set.plan(&mask, kind)?;
                set.plan(&sidecar, OutputKind::any(kind.what))?;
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

/// The three files of one stored array `name.npy`: the values, the mask
/// `name_mask.npy` and the sidecar `name.json`.
fn array_files(p: &Path) -> [PathBuf; 3] {
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    [
        p.to_path_buf(),
        p.with_file_name(format!("{stem}_mask.npy")),
        p.with_extension("json"),
    ]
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
pub(crate) struct FieldReport {
    /// The evaluated fields as drawn, in component order: with a display
    /// scaling asked for, its values (each field's `arctan` says so); the
    /// stored arrays (`--npy`) and loop estimates use the values before it.
    pub(crate) fields: Vec<Field>,
    /// The adapter the fields were computed on, described (GPU engine only).
    pub(crate) adapter: Option<String>,
    /// The files written, in order.
    pub(crate) written: Vec<PathBuf>,
    /// Stage times.
    pub(crate) stages: Stages,
    /// The numbers of every overlaid loop.
    pub(crate) loops: Vec<LoopNumbers>,
}

/// Colours of overlaid loops, in order.
const LOOP_COLOURS: [Rgba; 4] = [
    Rgba::BLACK,
    Rgba::rgb(230, 120, 0),
    Rgba::rgb(0, 150, 70),
    Rgba::rgb(140, 60, 170),
];

/// Default quantile of the robust colour limits of fields shown without a
/// display scaling: the 10th and 90th percentiles. The curl grows like the
/// inverse square of the distance to the singular line, so its tails are
/// heavy: on the default 3-link 512² grid of dA_x the median |value| is
/// 0.56, the 90th percentile 14 and the 99th 1160; limits at the 1st and
/// 99th percentiles leave all but the singular line one colour.
pub(crate) const ROBUST_QUANTILE: f64 = 0.10;

/// The figure of `fields` (one panel each) with the run's provenance
/// (command line and component names as metadata); colour limits `limits`
/// (robust ones where no field has a display scaling: at
/// `limits.quantile`, [`ROBUST_QUANTILE`] when that is `None`); the robot,
/// commanded pair and slice in the title (the slice under the panels when
/// it does not fit the title's line), the axes in rad; every loop over
/// every panel with a legend entry (and the masked points, grey, where a
/// field has any: [`MASKED_LABEL`]), and under the panels a caption line
/// per loop.
#[must_use]
pub(crate) fn figure_of(
    fields: &[Field],
    options: &FieldPanelOptions,
    limits: ColourLimits,
    scale: f32,
    loops: &[(GaitLoop, LoopNumbers)],
) -> Figure {
    let unscaled = fields.iter().all(|f| f.arctan.is_none());
    let limits = ColourLimits {
        quantile: unscaled.then(|| limits.quantile.unwrap_or(ROBUST_QUANTILE)),
        ..limits
    };
    let mut fig = angle_units(with_colour_limits(field_figure(fields, options), limits))
        .scale(scale)
        .meta("Comment", export::command_line());
    // The robot, the pair and the slice in the title; a slice too long for
    // the title's line goes under the panels.
    let mut lines = Vec::new();
    if let Some(f) = fields.first() {
        let (head, slice) = robot_title(&f.grid);
        let title = match &slice {
            Some(s) => format!("{head}; slice {s}"),
            None => head.clone(),
        };
        let width = snakephase::figure::text::layout_line(&title, 1.5 * fig.font_size).width;
        if width <= 0.95 * fig.width as f32 {
            fig.title = Some(title);
        } else {
            fig.title = Some(head);
            lines.extend(slice.map(|s| format!("slice: {s}")));
        }
    }
    lines.extend(loops.iter().map(|(_, n)| n.caption()));
    // The masked points (singular configurations, or values that are not
    // finite) are drawn grey: the legend says so.
    for (panel, f) in fig.panels.iter_mut().zip(fields) {
        if f.valid_fraction() < 1.0 {
            panel.layers.push(Layer::Markers(Markers {
                points: Vec::new(),
                shape: MarkerShape::Square,
                size: 9.0,
                color: Rgba::MASKED,
                label: Some(MASKED_LABEL.into()),
            }));
            panel.legend = Some(Legend::UpperLeft);
        }
    }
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
    }
    if !lines.is_empty() {
        // Caption rows under the panels (the figure keeps its size): the
        // slice if it did not fit the title, then one line per loop, each
        // wrapped to the caption's box.
        let lines = fit_caption(&lines, fig.font_size, fig.width as f32);
        let rows = 16;
        let cols = fig.grid.1;
        let need = 22.0 * lines.len() as f64 + 26.0;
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

/// What a field figure shows, for its title: the robot and the commanded
/// pair ("4-link robot (R = 1), commanded α_1, α_2"), and the slice, the
/// value of every passive joint ("α_3 = 0.2 (rad)"; joints at 0 summed up
/// as "others 0"), if the robot has passive joints.
fn robot_title(grid: &ShapeGrid) -> (String, Option<String>) {
    let (i, j) = (
        grid.commanded.first.number(),
        grid.commanded.second.number(),
    );
    let num = |v: f64| {
        let t = format!("{v:.4}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    let mut zero = 0;
    let mut slices: Vec<String> = Vec::new();
    for (k, s) in grid.slices.iter().enumerate() {
        let field::Slice::Affine { c0, ci, cj } = *s else {
            continue;
        };
        if (c0, ci, cj) == (0.0, 0.0, 0.0) {
            zero += 1;
            continue;
        }
        let mut terms = Vec::new();
        for (c, n) in [(ci, i), (cj, j)] {
            if c != 0.0 {
                terms.push(format!("{}·{}", num(c), joint_label(n)));
            }
        }
        if c0 != 0.0 || terms.is_empty() {
            terms.push(num(c0));
        }
        slices.push(format!("{} = {}", joint_label(k + 1), terms.join(" + ")));
    }
    // Passive joints at 0 are summed up, so the title stays one short line.
    match (zero, slices.is_empty()) {
        (0, _) => {}
        (_, true) => slices.push("passive joints 0".into()),
        (_, false) => slices.push("others 0".into()),
    }
    let head = format!(
        "{}-link robot (R = {}), commanded {}, {}",
        grid.snake.links(),
        num(grid.snake.link_length()),
        joint_label(i),
        joint_label(j)
    );
    let slice =
        (!slices.is_empty()).then(|| format!("{} (rad)", slices.join(", ")).replace("+ -", "− "));
    (head, slice)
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

/// Runs a `field` job: evaluates the values (a display scaling is applied
/// afterwards, to the figure and `--npy-scaled` only), builds the figure
/// when one is written, renders and encodes it, and writes every file
/// atomically. A GPU context is made on `backend` only when the engine or
/// the PNG needs one and `ctx` is `None`; one context serves both compute
/// and rendering.
///
/// # Errors
/// [`InputError`] for an adapter without f64 or a component the grid cannot
/// give; GPU, render and I/O failures.
pub(crate) fn run(
    job: &FieldJob,
    outputs: &FieldOutputs,
    backend: Backend,
    ctx: Option<&Context>,
) -> Result<FieldReport> {
    let mut stages = Stages::default();
    let mut set = outputs.plan(&job.components).map_err(InputError::of)?;
    let mut own: Option<Context> = None;
    let mut adapter = None;
    let raw_job = FieldJob {
        arctan: None,
        ..job.clone()
    };
    let fields = match job.engine {
        Engine::Cpu => {
            let t = Instant::now();
            let f = raw_job.evaluate_cpu().map_err(InputError::of)?;
            stages.push("compute (cpu)", t.elapsed());
            f
        }
        Engine::Gpu(precision) => {
            let c = context(ctx, &mut own, backend, &mut stages)?;
            adapter = Some(c.describe());
            std::thread::scope(|s| {
                // The figure's pipeline is built while the field computes
                // (on a software adapter the main thread mostly waits).
                if outputs.wants_png() {
                    s.spawn(|| snakephase::render::FigurePass::of(c));
                }
                raw_job.evaluate_gpu_timed(c, precision, &mut stages)
            })?
        }
    };
    let t = Instant::now();
    let numbers = measure_loops(&job.grid, &fields, &outputs.loops)?;
    if !outputs.loops.is_empty() {
        stages.push("loops", t.elapsed());
    }
    let prov = Provenance {
        engine: job.engine,
        adapter: adapter.as_deref(),
    };
    let t = Instant::now();
    stage_arrays(&mut set, &fields, job.arctan, outputs, &prov)?;
    stages.push("encode arrays", t.elapsed());
    // The values are stored and measured: from here on the fields are
    // only drawn, so they take their display scaling in place.
    let fields: Vec<Field> = fields.into_iter().map(|f| scaled(f, job.arctan)).collect();
    let mut files = Vec::new();
    files.extend(encode_outputs(
        &fields,
        outputs,
        &numbers,
        |stages| context(ctx, &mut own, backend, stages),
        &mut stages,
    )?);
    if let Some(p) = &outputs.summary {
        // The adapter that computed or drew the fields, where one did.
        let prov = ctx
            .or(own.as_ref())
            .map_or_else(export::Provenance::build, Context::provenance);
        let v: Vec<serde_json::Value> = numbers.iter().map(|(_, n)| n.to_json()).collect();
        let doc = serde_json::json!({
            "components": job.components.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "grid": {"x": [job.grid.x.lo, job.grid.x.hi, job.grid.x.n], "y": [job.grid.y.lo, job.grid.y.hi, job.grid.y.n]},
            "slices": slices_json(&job.grid),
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

/// `f` with the display scaling v ↦ atan(k v)/k applied to every valid
/// value, in place (`None`: unchanged). Masked points hold 0 before and
/// after (atan 0 = 0). The values are mapped in parallel, f64 values as
/// [`Arctan::apply`] does, f32 values in f32 ([`Arctan::apply_f32`]).
fn scaled(mut f: Field, arctan: Option<Arctan>) -> Field {
    use rayon::prelude::*;
    let Some(k) = arctan else {
        return f;
    };
    match &mut f.values {
        Values::F32(v) => v
            .par_chunks_mut(SCALE_CHUNK)
            .for_each(|part| k.apply_f32(part)),
        Values::F64(v) => v
            .par_iter_mut()
            .with_min_len(SCALE_CHUNK)
            .for_each(|x| *x = k.apply(*x)),
    }
    f.arctan = Some(k);
    f
}

/// Values per parallel task of [`scaled`].
const SCALE_CHUNK: usize = 1 << 14;

/// Where and how a run's fields were computed, for the sidecars.
struct Provenance<'a> {
    engine: Engine,
    adapter: Option<&'a str>,
}

/// Each joint off the axes with its slice, `aK: {c0, ci, cj}` (its value
/// c0 + ci·α_i + cj·α_j, rad).
fn slices_json(g: &ShapeGrid) -> serde_json::Map<String, serde_json::Value> {
    g.slices
        .iter()
        .enumerate()
        .filter_map(|(l, sl)| match sl {
            field::Slice::Commanded => None,
            field::Slice::Affine { c0, ci, cj } => Some((
                format!("a{}", l + 1),
                serde_json::json!({"c0": c0, "ci": ci, "cj": cj}),
            )),
        })
        .collect()
}

/// The sidecar of a stored field: everything a reader needs to rebuild the
/// axes and know what the array holds. Keys: `values` and `mask` (file
/// names), `component`, `shape` ([ny, nx] or [ny, nx, 2]: row iy is α_j,
/// column ix is α_i), `x` and `y` ({`joint`, `lo`, `hi`, `n`}, rad: point
/// k at lo + k (hi − lo)/(n − 1)), `commanded`, `slices` (each other
/// joint's value at a grid point, rad, as `c0 + ci·α_i + cj·α_j`),
/// `scaling` (null, or {`kind`: "atan(k v)/k", `k`}), `precision`
/// ("f32"/"f64"), `engine` ("gpu"/"cpu"), `adapter`, `masked_fraction`,
/// `links`, `link_length`, `command_line`.
#[must_use]
pub(crate) fn sidecar_json(
    f: &Field,
    files: &[PathBuf; 3],
    engine: Engine,
    adapter: Option<&str>,
) -> serde_json::Value {
    let g = &f.grid;
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
    let axis = |joint: snakephase::model::Joint, a: &field::Axis| serde_json::json!({"joint": format!("a{}", joint.number()), "lo": a.lo, "hi": a.hi, "n": a.n});
    let slices = slices_json(g);
    let mut shape = vec![f.ny(), f.nx()];
    if f.channels() == 2 {
        shape.push(2);
    }
    serde_json::json!({
        "values": name(&files[0]),
        "mask": name(&files[1]),
        "mask_doc": "uint8, shape [ny, nx]: 1 = valid, 0 = masked (singular or not finite; the value there is 0)",
        "component": f.component.name(),
        "shape": shape,
        "x": axis(g.commanded.first, &g.x),
        "y": axis(g.commanded.second, &g.y),
        "commanded": [format!("a{}", g.commanded.first.number()), format!("a{}", g.commanded.second.number())],
        "slices": slices,
        "scaling": f.arctan.map(|k| serde_json::json!({"kind": "atan(k v)/k", "k": k.0})),
        "precision": match f.precision() { Precision::F32 => "f32", Precision::F64 => "f64" },
        "engine": match engine { Engine::Cpu => "cpu", Engine::Gpu(_) => "gpu" },
        "adapter": adapter,
        "masked_fraction": 1.0 - f.valid_fraction(),
        "links": g.snake.links(),
        "link_length": g.snake.link_length(),
        "command_line": export::command_line(),
    })
}

/// Stages the stored arrays of every field, each as values, mask and
/// sidecar (the values straight from the field's memory, behind their
/// `.npy` header), and returns their paths in order.
fn stage_arrays(
    set: &mut OutputSet,
    fields: &[Field],
    arctan: Option<Arctan>,
    outputs: &FieldOutputs,
    prov: &Provenance<'_>,
) -> Result<Vec<PathBuf>> {
    let many = fields.len() > 1;
    let mut staged = Vec::new();
    for f in fields {
        for (p, want_scaled) in outputs.arrays_of(f.component, many) {
            let stored = if want_scaled {
                Cow::Owned(scaled(f.clone(), arctan))
            } else {
                Cow::Borrowed(f)
            };
            let names = array_files(&p);
            let doc = sidecar_json(&stored, &names, prov.engine, prov.adapter);
            let [values, mask, sidecar] = names;
            let (header, data) = export::field_npy_parts(&stored);
            set.stage_parts(&values, &[&header, &data])?;
            let (header, data) = export::mask_npy_parts(f);
            set.stage_parts(&mask, &[&header, data])?;
            let doc = serde_json::to_vec_pretty(&doc).context("encoding the sidecar")?;
            set.stage(&sidecar, &doc)?;
            staged.extend([values, mask, sidecar]);
        }
    }
    Ok(staged)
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

/// The bytes of the figure files, in write order: the PNG, the SVG.
/// `ctx` supplies the render context when a PNG is written.
fn encode_outputs<'c>(
    fields: &[Field],
    outputs: &FieldOutputs,
    loops: &[(GaitLoop, LoopNumbers)],
    ctx: impl FnOnce(&mut Stages) -> Result<&'c Context>,
    stages: &mut Stages,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let want_png = outputs.wants_png();
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if !want_png && outputs.svg.is_none() {
        return Ok(files);
    }
    // The figure (contours, quiver, colour ranges) only when one is written.
    let t = Instant::now();
    let figure = figure_of(
        fields,
        &outputs.figure,
        outputs.limits,
        outputs.scale,
        loops,
    );
    stages.push("figure", t.elapsed());
    let mut provenance = export::Provenance::build().with_precision(export::precision_of(fields));
    if want_png {
        let c = ctx(stages)?;
        let (img, times) = snakephase::render::render_rgba_timed(c, &figure)?;
        stages.push_secs("layout", times.layout_secs);
        stages.push_secs("render", times.render_secs);
        stages.push_secs("readback", times.readback_secs);
        let t = Instant::now();
        provenance = c.provenance().with_precision(export::precision_of(fields));
        let bytes = snakephase::render::encode_with(&figure, &img, &provenance)?;
        let path = outputs.png.clone().unwrap_or_else(|| {
            let components: Vec<Component> = fields.iter().map(|f| f.component).collect();
            default_png(&components)
        });
        files.push((path, bytes));
        stages.push("encode", t.elapsed());
    }
    if let Some(p) = &outputs.svg {
        let t = Instant::now();
        let svg = snakephase::render::svg::to_svg_with(&figure, &provenance);
        files.push((p.clone(), svg.into_bytes()));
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
    // The fields hold values, never a display scaling.
    let raw = fields;
    Ok(loops
        .iter()
        .map(|lp| (lp.clone(), loop_numbers(grid, raw, det.as_ref(), lp)))
        .collect())
}

/// The legend entry of a field's masked points.
pub(crate) const MASKED_LABEL: &str = "singular or not finite (masked)";

#[cfg(test)]
mod tests {
    use super::*;
    use snakephase::field::{cpu, Axis, BodyRow, Slice};
    use snakephase::figure::Layer;
    use snakephase::model::{Commanded, Joint, Snake};

    /// The figure of dA_x (and dA_theta with `two`) of an m-link robot
    /// commanded at α_1, α_2 with the given constant slices.
    fn figure(links: usize, slices: &[(usize, f64)], two: bool) -> Figure {
        let snake = Snake::new(links, 1.0).unwrap();
        let cmd = Commanded::new(&snake, 1, 2).unwrap();
        let axis = Axis::new(-1.0, 1.0, 8).unwrap();
        let mut grid = ShapeGrid::new(snake, cmd, axis, axis);
        for &(k, v) in slices {
            grid = grid
                .with_slice(Joint::new(k).unwrap(), Slice::constant(v))
                .unwrap();
        }
        let mut components = vec![Component::DA(BodyRow::X)];
        if two {
            components.push(Component::DA(BodyRow::Theta));
        }
        let fields = cpu::evaluate_many(&grid, &components, None).unwrap();
        figure_of(
            &fields,
            &FieldPanelOptions::default(),
            ColourLimits::default(),
            1.0,
            &[],
        )
    }

    /// A panel's legend names the masked points exactly when its field has
    /// some: the 3-link robot's singular diagonal α_1 = α_2 lies on the
    /// square grid; a grid off the diagonal has none.
    #[test]
    fn masked_points_are_in_the_legend() {
        let named = |x: (f64, f64), y: (f64, f64)| -> (bool, bool) {
            let snake = Snake::new(3, 1.0).unwrap();
            let cmd = Commanded::new(&snake, 1, 2).unwrap();
            let grid = ShapeGrid::new(
                snake,
                cmd,
                Axis::new(x.0, x.1, 8).unwrap(),
                Axis::new(y.0, y.1, 8).unwrap(),
            );
            let fields = cpu::evaluate_many(&grid, &[Component::DA(BodyRow::X)], None).unwrap();
            let fig = figure_of(
                &fields,
                &FieldPanelOptions::default(),
                ColourLimits::default(),
                1.0,
                &[],
            );
            let entry = fig.panels[0].layers.iter().any(
                |l| matches!(l, Layer::Markers(m) if m.label.as_deref() == Some(MASKED_LABEL)),
            );
            (entry, fields[0].valid_fraction() < 1.0)
        };
        assert_eq!(named((-1.0, 1.0), (-1.0, 1.0)), (true, true));
        assert_eq!(named((0.5, 1.0), (-1.0, -0.5)), (false, false));
    }

    /// The text lines of the caption panel (the last), if any.
    fn caption(fig: &Figure) -> Vec<String> {
        fig.panels
            .last()
            .map(|p| {
                p.layers
                    .iter()
                    .filter_map(|l| match l {
                        Layer::Text(t) => Some(t.text.clone()),
                        _ => None,
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    #[test]
    fn the_figure_names_robot_pair_and_slice() {
        let fig = figure(4, &[(3, 0.2)], true);
        assert_eq!(
            fig.title.as_deref(),
            Some("4-link robot (R = 1), commanded α_{1}, α_{2}; slice α_{3} = 0.2 (rad)")
        );
        assert_eq!(fig.panels[0].x.label, "α_{1} (rad)");
        assert_eq!(fig.panels[1].y.label, "α_{2} (rad)");
        assert_eq!(fig.panels.len(), 2, "no caption panel");
        // Too long for the title's line of one panel: the slice goes under it.
        let fig = figure(9, &[(4, 0.3), (5, -0.25), (7, 1.5)], false);
        assert_eq!(
            fig.title.as_deref(),
            Some("9-link robot (R = 1), commanded α_{1}, α_{2}")
        );
        assert_eq!(
            caption(&fig),
            ["slice: α_{4} = 0.3, α_{5} = -0.25, α_{7} = 1.5, others 0 (rad)"]
        );
        // No passive joint: no slice.
        let fig = figure(3, &[], false);
        assert_eq!(
            fig.title.as_deref(),
            Some("3-link robot (R = 1), commanded α_{1}, α_{2}")
        );
        assert_eq!(fig.panels.len(), 1);
    }

    /// Every caption line lies inside the caption's box as laid out (a
    /// slice too long for one line is wrapped, none of it lost).
    #[test]
    fn the_caption_fits_its_box() {
        use snakephase::figure::layout::{layout, Item, Metrics};
        use snakephase::figure::text::layout_line;
        let slices: Vec<(usize, f64)> = (3..=11).map(|k| (k, 0.1 * k as f64 - 0.55)).collect();
        let fig = figure(12, &slices, false);
        let lines = caption(&fig);
        assert!(lines.len() > 1, "{lines:?}");
        let words: Vec<String> = lines
            .join(" ")
            .split_whitespace()
            .map(String::from)
            .collect();
        assert!(words.iter().any(|w| w == "α_{11}"), "{words:?}");
        let m = Metrics::new(fig.font_size, fig.scale);
        let right = fig.width as f32 * fig.scale - m.pad - m.right_pad;
        let scene = layout(&fig);
        for it in &scene.items {
            if let Item::Text {
                pos, text, size, ..
            } = it
            {
                if lines.contains(text) {
                    let end = pos[0] + layout_line(text, *size).width;
                    assert!(end <= right, "{text:?} ends at {end} > {right}");
                }
            }
        }
    }
}
