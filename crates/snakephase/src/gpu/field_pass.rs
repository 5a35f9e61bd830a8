//! The field compute pass: evaluates one or more [`Component`]s over a
//! [`ShapeGrid`] from one per-point solve in `shaders/field_pass.wgsl`, in
//! f32 or f64, in tiles that fit a memory budget; while the adapter computes
//! one tile the previous one is read back. CPU twin: [`crate::field::cpu`].

use std::collections::VecDeque;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::field_codegen::{self, Output};
use super::{readback, Context, GpuError};
use crate::field::{Arctan, Component, Field, FieldError, Precision, ShapeGrid, Slice, Values};
use crate::model::kinematics::{SINGULAR_TOL_F32, SINGULAR_TOL_F64};

const FIELD_WGSL: &str = include_str!("../../shaders/field_pass.wgsl");
const TRIG_F32: &str = include_str!("../../shaders/shared/trig_f32.wgsl");
const TRIG_F64: &str = include_str!("../../shaders/shared/trig_f64.wgsl");

/// Invocations per workgroup (`WG` in the shader's prelude), along a grid
/// row.
const WORKGROUP: u32 = 64;

/// Most points per tile on a CPU adapter (lavapipe, llvmpipe): a tile's
/// buffers, two tiles in flight, then stay in the caches (1 MiB a tile for
/// one f32 value per point) instead of touching fresh memory.
const CPU_TILE_POINTS: u64 = 1 << 16;

fn prelude(precision: Precision, links: usize) -> String {
    let (alias, trig) = match precision {
        Precision::F32 => ("alias real = f32;\n", TRIG_F32),
        Precision::F64 => ("alias real = f64;\n", TRIG_F64),
    };
    format!("{alias}const M: u32 = {links}u;\nconst WG: u32 = {WORKGROUP}u;\n{trig}\n")
}

/// The WGSL program for one robot, commanded pair (0-based) and output
/// ([`shader_source_many`] of `[out]`).
#[must_use]
#[cfg(test)]
pub(crate) fn shader_source(
    precision: Precision,
    links: usize,
    ci: usize,
    cj: usize,
    out: Output,
) -> String {
    shader_source_many(precision, links, ci, cj, &[out])
}

/// The WGSL program for one robot, commanded pair (0-based) and outputs,
/// all stored from one solve per point: the prelude (`real`, `const M`,
/// `const WG`, trigonometry), the generated `eval_store`, and
/// `field_pass.wgsl`.
#[must_use]
pub(crate) fn shader_source_many(
    precision: Precision,
    links: usize,
    ci: usize,
    cj: usize,
    outs: &[Output],
) -> String {
    format!(
        "{}{}\n{FIELD_WGSL}",
        prelude(precision, links),
        field_codegen::eval_store(links, ci, cj, outs)
    )
}

/// Layout of the `prm` storage array of `shaders/field_pass.wgsl`: indices
/// of reals (the `PRM_*` constants there). Per joint l (0-based), the
/// affine slice α_l = c0 + ci·α_i + cj·α_j sits at
/// `SLICES + SLICE_STRIDE · l` (c0, then ci, then cj).
pub mod prm {
    /// Link length R.
    pub const LINK_LENGTH: usize = 0;
    /// α_i of grid column 0, rad.
    pub const X_LO: usize = 1;
    /// α_i step between columns, rad.
    pub const X_STEP: usize = 2;
    /// α_j of grid row 0, rad.
    pub const Y_LO: usize = 3;
    /// α_j step between rows, rad.
    pub const Y_STEP: usize = 4;
    /// k of the arctan display map atan(k·v)/k.
    pub const ARCTAN_K: usize = 5;
    /// Smallest row-normalised pivot of a regular point.
    pub const SINGULAR_TOL: usize = 6;
    /// Largest finite value of the precision.
    pub const MAX_FINITE: usize = 7;
    /// First slice coefficient.
    pub const SLICES: usize = 8;
    /// Reals per joint slice.
    pub const SLICE_STRIDE: usize = 3;
    /// Index of the first coefficient (c0) of joint `l`'s slice.
    #[must_use]
    pub(crate) const fn slice(l: usize) -> usize {
        SLICES + SLICE_STRIDE * l
    }
}

/// Mirrors `struct Params` in `shaders/field_pass.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ParamsRaw {
    links: u32,
    nx: u32,
    row0: u32,
    count: u32,
    use_arctan: u32,
    _pad: [u32; 3],
}

/// What the shader stores for `c` on this grid.
fn output_of(grid: &ShapeGrid, c: Component) -> Result<Output, FieldError> {
    grid.check_component(c)?;
    let passive_row = |j: crate::model::Joint| -> usize {
        let before = (0..j.index())
            .filter(|&l| l != grid.commanded.first.index() && l != grid.commanded.second.index())
            .count();
        3 + before
    };
    Ok(match c {
        Component::A(r) => Output::Row(r.index()),
        Component::DA(r) => Output::Curl(r.index()),
        Component::TotalDA(r) => Output::Total(r.index()),
        Component::J(j) => Output::Row(passive_row(j)),
        Component::DJ(j) => Output::Curl(passive_row(j)),
        Component::Det => Output::Det,
    })
}

fn real_size(p: Precision) -> u64 {
    match p {
        Precision::F32 => 4,
        Precision::F64 => 8,
    }
}

/// GPU bytes one point of `c` needs: values and mask, on the device and in
/// the readback staging buffer.
#[must_use]
pub(crate) fn bytes_per_point(c: Component, p: Precision) -> u64 {
    2 * (c.channels() as u64 * real_size(p) + 4)
}

/// GPU bytes a whole grid of `points` would need in one dispatch.
#[must_use]
pub(crate) fn bytes_needed(points: usize, c: Component, p: Precision) -> u64 {
    points as u64 * bytes_per_point(c, p)
}

/// A compiled field pipeline's key: the commanded pair (0-based) and the
/// outputs it stores.
type PipelineKey = (usize, usize, Vec<Output>);

/// The field pass for one precision and number of links. Build once,
/// evaluate many grids of that robot: one pipeline per commanded pair and
/// list of outputs, compiled on first use and cached.
#[derive(Debug)]
pub struct FieldPass {
    pipelines: std::sync::Mutex<std::collections::HashMap<PipelineKey, wgpu::ComputePipeline>>,
    layout: wgpu::BindGroupLayout,
    precision: Precision,
    links: usize,
}

impl FieldPass {
    /// Compiles the pass.
    ///
    /// # Errors
    /// [`GpuError::NoF64`] when f64 is asked for on an adapter without it;
    /// [`GpuError::Operation`] if the shader fails to compile.
    pub fn new(ctx: &Context, precision: Precision, links: usize) -> Result<Self, GpuError> {
        if precision == Precision::F64 && !ctx.has_f64() {
            return Err(GpuError::NoF64 {
                adapter: ctx.info.name.clone(),
            });
        }
        let device = &ctx.device;
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("field"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, false),
                storage(3, false),
            ],
        });
        Ok(Self {
            pipelines: Default::default(),
            layout,
            precision,
            links,
        })
    }

    fn compile(&self, ctx: &Context, source: &str) -> Result<wgpu::ComputePipeline, GpuError> {
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("field"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("field"),
            bind_group_layouts: &[Some(&self.layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("field"),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Operation(format!("field shader: {e}")));
        }
        Ok(pipeline)
    }

    /// The pipeline for this grid and outputs.
    fn pipeline(
        &self,
        ctx: &Context,
        grid: &ShapeGrid,
        outs: &[Output],
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let (ci, cj) = (grid.commanded.first.index(), grid.commanded.second.index());
        let key = (ci, cj, outs.to_vec());
        let mut cache = self
            .pipelines
            .lock()
            .map_err(|_| GpuError::Operation("field pipeline cache poisoned".into()))?;
        if let Some(p) = cache.get(&key) {
            return Ok(p.clone());
        }
        let source = shader_source_many(self.precision, self.links, ci, cj, outs);
        let p = self.compile(ctx, &source)?;
        cache.insert(key, p.clone());
        Ok(p)
    }

    /// The precision this pass computes in.
    #[must_use]
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Largest number of points one dispatch of `outs` takes within
    /// `budget_bytes` and the device limits.
    fn tile_points(&self, ctx: &Context, outs: &[Output], budget_bytes: u64) -> u64 {
        let rs = real_size(self.precision);
        let channels: u64 = outs.iter().map(|o| o.channels() as u64).sum();
        let per = 2 * (channels * rs + 4 * outs.len() as u64);
        let by_budget = (budget_bytes / per).max(1);
        let max_binding = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        let by_binding = (max_binding / (channels * rs)).min(max_binding / (4 * outs.len() as u64));
        by_budget.min(by_binding)
    }

    /// Grid rows of `nx` points one dispatch takes: [`Self::tile_points`],
    /// on a CPU adapter at most [`CPU_TILE_POINTS`], at least one row, at
    /// most one workgroup row per row of the dispatch.
    fn tile_rows(&self, ctx: &Context, outs: &[Output], budget_bytes: u64, nx: u64) -> u64 {
        let mut points = self.tile_points(ctx, outs, budget_bytes);
        if ctx.info.device_type == wgpu::DeviceType::Cpu {
            points = points.min(CPU_TILE_POINTS);
        }
        let max_wg = u64::from(ctx.limits.max_compute_workgroups_per_dimension);
        (points / nx).clamp(1, max_wg)
    }

    /// The `prm` storage array (layout [`prm`]) of `grid`, as bytes of
    /// this pass's precision.
    fn param_bytes(&self, grid: &ShapeGrid, arctan: Option<Arctan>) -> Vec<u8> {
        let tol = match self.precision {
            Precision::F32 => SINGULAR_TOL_F32,
            Precision::F64 => SINGULAR_TOL_F64,
        };
        let max_finite = match self.precision {
            Precision::F32 => f64::from(f32::MAX),
            Precision::F64 => f64::MAX,
        };
        let mut prm = vec![0.0; prm::slice(grid.slices.len())];
        prm[prm::LINK_LENGTH] = grid.snake.link_length();
        prm[prm::X_LO] = grid.x.lo;
        prm[prm::X_STEP] = grid.x.step();
        prm[prm::Y_LO] = grid.y.lo;
        prm[prm::Y_STEP] = grid.y.step();
        prm[prm::ARCTAN_K] = arctan.map_or(1.0, |a| a.0);
        prm[prm::SINGULAR_TOL] = tol;
        prm[prm::MAX_FINITE] = max_finite;
        for (l, s) in grid.slices.iter().enumerate() {
            if let Slice::Affine { c0, ci, cj } = *s {
                prm[prm::slice(l)..prm::slice(l + 1)].copy_from_slice(&[c0, ci, cj]);
            }
        }
        match self.precision {
            Precision::F32 => {
                bytemuck::cast_slice(&prm.iter().map(|&v| v as f32).collect::<Vec<f32>>()).to_vec()
            }
            Precision::F64 => bytemuck::cast_slice(&prm).to_vec(),
        }
    }

    /// Evaluates `c` over `grid`, in tiles of at most `budget_bytes` of GPU
    /// memory ([`Self::evaluate_many`] of one component).
    ///
    /// # Errors
    /// As [`Self::evaluate_many`].
    pub fn evaluate(
        &self,
        ctx: &Context,
        grid: &ShapeGrid,
        c: Component,
        arctan: Option<Arctan>,
        budget_bytes: u64,
    ) -> Result<Field, GpuError> {
        let mut fields = self.evaluate_many(ctx, grid, &[c], arctan, budget_bytes)?;
        fields
            .pop()
            .ok_or_else(|| GpuError::Operation("field pass returned no field".into()))
    }

    /// Evaluates every component of `cs` over `grid` from one solve per
    /// point (one pipeline, one dispatch per tile), in tiles of at most
    /// `budget_bytes` of GPU memory per dispatch; two tiles are in flight,
    /// so one is read back while the next is computed.
    ///
    /// # Errors
    /// [`GpuError::Operation`] for device failures; a component that needs a
    /// passive joint the grid lacks is reported as such.
    pub fn evaluate_many(
        &self,
        ctx: &Context,
        grid: &ShapeGrid,
        cs: &[Component],
        arctan: Option<Arctan>,
        budget_bytes: u64,
    ) -> Result<Vec<Field>, GpuError> {
        if grid.snake.links() != self.links {
            return Err(GpuError::Operation(format!(
                "field pass built for {} links, grid has {}",
                self.links,
                grid.snake.links()
            )));
        }
        if cs.is_empty() {
            return Ok(Vec::new());
        }
        let outs = cs
            .iter()
            .map(|&c| output_of(grid, c))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| GpuError::Operation(e.to_string()))?;
        let (nx, ny) = (grid.x.n as u64, grid.y.n as u64);
        let max_wg = ctx.limits.max_compute_workgroups_per_dimension;
        let gx = nx.div_ceil(u64::from(WORKGROUP));
        if gx > u64::from(max_wg) {
            return Err(GpuError::Operation(format!(
                "a grid row of {nx} points needs {gx} workgroups, the adapter allows {max_wg}"
            )));
        }
        let points = nx * ny;
        let tile_rows = self.tile_rows(ctx, &outs, budget_bytes, nx).min(ny);
        let tile = tile_rows * nx;
        let layout = TileLayout::new(&outs, real_size(self.precision));
        let prm_buf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("field params"),
                contents: &self.param_bytes(grid, arctan),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let n_slots = if tile_rows < ny { 2 } else { 1 };
        let slots: Vec<TileSlot> = (0..n_slots)
            .map(|_| TileSlot::new(ctx, &self.layout, &prm_buf, &layout, tile))
            .collect();
        // The output arrays' pages are touched on a second thread while the
        // shader compiles (or loads from the driver's cache) here.
        let (pipeline, out) = std::thread::scope(|scope| {
            let arrays = scope.spawn(|| output_arrays(cs, self.precision, points as usize));
            let pipeline = self.pipeline(ctx, grid, &outs);
            (pipeline, arrays.join())
        });
        let pipeline = pipeline?;
        let mut out =
            out.map_err(|_| GpuError::Operation("allocating the field arrays failed".into()))?;
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut in_flight: VecDeque<(usize, u64, u64, wgpu::SubmissionIndex)> = VecDeque::new();
        let mut row0 = 0u64;
        let mut next_slot = 0;
        while row0 < ny || !in_flight.is_empty() {
            if row0 < ny && in_flight.len() < slots.len() {
                let rows = tile_rows.min(ny - row0);
                let raw = ParamsRaw {
                    links: grid.snake.links() as u32,
                    nx: nx as u32,
                    row0: row0 as u32,
                    count: (rows * nx) as u32,
                    use_arctan: u32::from(arctan.is_some()),
                    _pad: [0; 3],
                };
                let slot = &slots[next_slot];
                let index = slot.submit(ctx, &pipeline, &raw, (gx as u32, rows as u32), &layout);
                in_flight.push_back((next_slot, row0 * nx, rows * nx, index));
                next_slot = (next_slot + 1) % slots.len();
                row0 += rows;
                continue;
            }
            let Some((k, at, count, index)) = in_flight.pop_front() else {
                break;
            };
            let len = layout.bytes(count);
            slots[k].staging.read_with(ctx, len, index, |bytes| {
                layout.unpack(bytes, at as usize, count as usize, &mut out);
            })?;
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Operation(format!("field pass: {e}")));
        }
        Ok(cs
            .iter()
            .zip(out)
            .map(|(&c, (values, valid))| Field {
                grid: grid.clone(),
                component: c,
                arctan,
                values,
                valid,
            })
            .collect())
    }
}

/// Zeroed values (`points × channels` per component) and masks of every
/// component, each page of them written once, so that its page fault is
/// taken now and not while tiles are read back.
fn output_arrays(
    cs: &[Component],
    precision: Precision,
    points: usize,
) -> Vec<(Values, Vec<bool>)> {
    fn touched<T: Copy + Default>(n: usize) -> Vec<T> {
        let mut v = vec![T::default(); n];
        let page = (4096 / std::mem::size_of::<T>()).max(1);
        for x in v.iter_mut().step_by(page) {
            *x = std::hint::black_box(T::default());
        }
        v
    }
    cs.iter()
        .map(|c| {
            let n = points * c.channels();
            let values = match precision {
                Precision::F32 => Values::F32(touched(n)),
                Precision::F64 => Values::F64(touched(n)),
            };
            (values, touched(points))
        })
        .collect()
}

/// Where the outputs of one tile of `count` points lie in its buffers (and
/// in the staging buffer, values then masks): output k's values at
/// `base_k · count` reals (base_k: the channels of the outputs before it),
/// its mask at `k · count` u32 after all values.
struct TileLayout {
    /// (channel base, channels) per output.
    outputs: Vec<(usize, usize)>,
    /// Channels of all outputs.
    channels: usize,
    /// Bytes per real.
    real: usize,
}

impl TileLayout {
    fn new(outs: &[Output], real: u64) -> Self {
        let mut base = 0;
        let outputs = outs
            .iter()
            .map(|o| {
                let b = base;
                base += o.channels();
                (b, o.channels())
            })
            .collect();
        Self {
            outputs,
            channels: base,
            real: real as usize,
        }
    }

    /// Value bytes of a tile of `count` points.
    fn value_bytes(&self, count: u64) -> u64 {
        count * (self.channels * self.real) as u64
    }

    /// Mask bytes of a tile of `count` points.
    fn mask_bytes(&self, count: u64) -> u64 {
        count * 4 * self.outputs.len() as u64
    }

    /// Staging bytes of a tile of `count` points.
    fn bytes(&self, count: u64) -> u64 {
        self.value_bytes(count) + self.mask_bytes(count)
    }

    /// Copies a read-back tile (points `at..at + count`) into the fields'
    /// values and masks; every invalid point holds the CPU's fill, 0, in
    /// all its channels, whatever the shader left there.
    fn unpack(&self, bytes: &[u8], at: usize, count: usize, out: &mut [(Values, Vec<bool>)]) {
        let (vals, masks) = bytes.split_at(self.value_bytes(count as u64) as usize);
        for (k, (&(base, ch), (values, valid))) in self.outputs.iter().zip(out).enumerate() {
            let src = &vals[base * count * self.real..(base + ch) * count * self.real];
            let range = at * ch..(at + count) * ch;
            match values {
                Values::F32(v) => bytemuck::cast_slice_mut(&mut v[range]).copy_from_slice(src),
                Values::F64(v) => bytemuck::cast_slice_mut(&mut v[range]).copy_from_slice(src),
            }
            let mask = &masks[k * count * 4..(k + 1) * count * 4];
            for (d, m) in valid[at..at + count].iter_mut().zip(mask.chunks_exact(4)) {
                *d = m != [0, 0, 0, 0];
            }
            fill_masked(values, valid, ch, at..at + count);
        }
    }
}

/// One tile's device buffers: values and masks (bindings 2 and 3),
/// uniforms, their bind group, and the staging buffer they are read back
/// through.
struct TileSlot {
    vals: wgpu::Buffer,
    mask: wgpu::Buffer,
    uniforms: wgpu::Buffer,
    bind: wgpu::BindGroup,
    staging: readback::Staging,
}

impl TileSlot {
    fn new(
        ctx: &Context,
        bind_layout: &wgpu::BindGroupLayout,
        prm: &wgpu::Buffer,
        layout: &TileLayout,
        tile: u64,
    ) -> Self {
        let device = &ctx.device;
        let storage = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let vals = storage("field values", layout.value_bytes(tile));
        let mask = storage("field mask", layout.mask_bytes(tile));
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("field uniforms"),
            size: std::mem::size_of::<ParamsRaw>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("field"),
            layout: bind_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: prm.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: vals.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: mask.as_entire_binding(),
                },
            ],
        });
        let staging = readback::Staging::new(ctx, "field readback", layout.bytes(tile));
        Self {
            vals,
            mask,
            uniforms,
            bind,
            staging,
        }
    }

    /// Dispatches one tile (`groups` workgroups in x and y) and the copy of
    /// its results to the staging buffer.
    fn submit(
        &self,
        ctx: &Context,
        pipeline: &wgpu::ComputePipeline,
        raw: &ParamsRaw,
        groups: (u32, u32),
        layout: &TileLayout,
    ) -> wgpu::SubmissionIndex {
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(raw));
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("field"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("field"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        }
        let count = u64::from(raw.count);
        let vbytes = layout.value_bytes(count);
        self.staging.copy_buffer(&mut enc, &self.vals, 0, vbytes);
        self.staging
            .copy_buffer(&mut enc, &self.mask, vbytes, layout.mask_bytes(count));
        ctx.queue.submit([enc.finish()])
    }
}

/// Masked means masked: every invalid point of `range` holds the CPU's
/// fill, 0, in all its `ch` channels.
fn fill_masked(values: &mut Values, valid: &[bool], ch: usize, range: std::ops::Range<usize>) {
    for p in range.filter(|&p| !valid[p]) {
        let r = p * ch..(p + 1) * ch;
        match values {
            Values::F32(v) => v[r].fill(0.0),
            Values::F64(v) => v[r].fill(0.0),
        }
    }
}
