//! The field compute pass: evaluates one [`Component`] over a [`ShapeGrid`]
//! in `shaders/field_pass.wgsl`, in f32 or f64, in tiles that fit a memory
//! budget. CPU twin: [`crate::field::cpu`].

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::field_codegen::{self, Output};
use super::{readback, Context, GpuError};
use crate::field::{Arctan, Component, Field, FieldError, Precision, ShapeGrid, Slice, Values};
use crate::model::kinematics::{SINGULAR_TOL_F32, SINGULAR_TOL_F64};

const FIELD_WGSL: &str = include_str!("../../shaders/field_pass.wgsl");
const TRIG_F32: &str = include_str!("../../shaders/shared/trig_f32.wgsl");
const TRIG_F64: &str = include_str!("../../shaders/shared/trig_f64.wgsl");

/// Invocations per workgroup (matches `@workgroup_size` in the shader).
const WORKGROUP: u32 = 64;

fn prelude(precision: Precision, links: usize) -> String {
    let (alias, trig) = match precision {
        Precision::F32 => ("alias real = f32;\n", TRIG_F32),
        Precision::F64 => ("alias real = f64;\n", TRIG_F64),
    };
    format!("{alias}const M: u32 = {links}u;\n{trig}\n")
}

/// The WGSL program for one robot, commanded pair (0-based) and output: the
/// prelude (`real`, `const M`, trigonometry), the generated `eval_point`,
/// and `field_pass.wgsl`.
#[must_use]
pub fn shader_source(
    precision: Precision,
    links: usize,
    ci: usize,
    cj: usize,
    out: Output,
) -> String {
    format!(
        "{}{}\n{FIELD_WGSL}",
        prelude(precision, links),
        field_codegen::eval_point(links, ci, cj, out)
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
    pub const fn slice(l: usize) -> usize {
        SLICES + SLICE_STRIDE * l
    }
}

/// Component codes, the `C_*` constants of `shaders/field_pass.wgsl`:
/// two columns of a row of X (−A or J).
pub const C_A: u32 = 0;
/// The curl of a row of X (dA or dJ).
pub const C_CURL: u32 = 1;
/// The row-normalised determinant.
pub const C_DET: u32 = 2;
/// The total Lie bracket D(−A) of a body row.
pub const C_TOTAL: u32 = 3;

/// Mirrors `struct Params` in `shaders/field_pass.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ParamsRaw {
    links: u32,
    ci: u32,
    cj: u32,
    code: u32,
    row: u32,
    nx: u32,
    offset: u32,
    count: u32,
    use_arctan: u32,
    row_stride: u32,
    _pad: [u32; 2],
}

/// What the shader computes: (code, row of X).
fn component_code(grid: &ShapeGrid, c: Component) -> Result<(u32, u32), FieldError> {
    grid.check_component(c)?;
    let passive_row = |j: crate::model::Joint| -> u32 {
        let before = (0..j.index())
            .filter(|&l| l != grid.commanded.first.index() && l != grid.commanded.second.index())
            .count();
        3 + before as u32
    };
    Ok(match c {
        Component::A(r) => (C_A, r.index() as u32),
        Component::DA(r) => (C_CURL, r.index() as u32),
        Component::TotalDA(r) => (C_TOTAL, r.index() as u32),
        Component::J(j) => (C_A, passive_row(j)),
        Component::DJ(j) => (C_CURL, passive_row(j)),
        Component::Det => (C_DET, 0),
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
pub fn bytes_per_point(c: Component, p: Precision) -> u64 {
    2 * (c.channels() as u64 * real_size(p) + 4)
}

/// GPU bytes a whole grid of `points` would need in one dispatch.
#[must_use]
pub fn bytes_needed(points: usize, c: Component, p: Precision) -> u64 {
    points as u64 * bytes_per_point(c, p)
}

/// The field pass for one precision and number of links. Build once,
/// evaluate many grids of that robot: one pipeline per commanded pair and
/// output, compiled on first use and cached.
#[derive(Debug)]
pub struct FieldPass {
    pipelines:
        std::sync::Mutex<std::collections::HashMap<(usize, usize, Output), wgpu::ComputePipeline>>,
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

    /// The pipeline for this grid and component.
    fn pipeline(
        &self,
        ctx: &Context,
        grid: &ShapeGrid,
        code: u32,
        row: u32,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let (ci, cj) = (grid.commanded.first.index(), grid.commanded.second.index());
        let out = match code {
            C_A => Output::Row(row as usize),
            C_CURL => Output::Curl(row as usize),
            C_TOTAL => Output::Total(row as usize),
            _ => Output::Det,
        };
        let key = (ci, cj, out);
        let mut cache = self
            .pipelines
            .lock()
            .map_err(|_| GpuError::Operation("field pipeline cache poisoned".into()))?;
        if let Some(p) = cache.get(&key) {
            return Ok(p.clone());
        }
        let p = self.compile(ctx, &shader_source(self.precision, self.links, ci, cj, out))?;
        cache.insert(key, p.clone());
        Ok(p)
    }

    /// The precision this pass computes in.
    #[must_use]
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Largest number of points one dispatch takes within `budget_bytes` and
    /// the device limits.
    fn tile_points(&self, ctx: &Context, c: Component, budget_bytes: u64) -> u64 {
        let per = bytes_per_point(c, self.precision);
        let value_bytes = c.channels() as u64 * real_size(self.precision);
        let by_budget = (budget_bytes / per).max(1);
        let max_binding = ctx
            .limits
            .max_storage_buffer_binding_size
            .min(ctx.limits.max_buffer_size);
        let by_binding = max_binding / value_bytes;
        let max_wg = u64::from(ctx.limits.max_compute_workgroups_per_dimension);
        let by_dispatch = max_wg * max_wg * u64::from(WORKGROUP);
        by_budget
            .min(by_binding)
            .min(by_dispatch)
            .max(u64::from(WORKGROUP))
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
    /// memory.
    ///
    /// # Errors
    /// [`GpuError::Operation`] for device failures; a component that needs a
    /// passive joint the grid lacks is reported as such.
    pub fn evaluate(
        &self,
        ctx: &Context,
        grid: &ShapeGrid,
        c: Component,
        arctan: Option<Arctan>,
        budget_bytes: u64,
    ) -> Result<Field, GpuError> {
        if grid.snake.links() != self.links {
            return Err(GpuError::Operation(format!(
                "field pass built for {} links, grid has {}",
                self.links,
                grid.snake.links()
            )));
        }
        let (code, row) =
            component_code(grid, c).map_err(|e| GpuError::Operation(e.to_string()))?;
        let pipeline = self.pipeline(ctx, grid, code, row)?;
        let device = &ctx.device;
        let points = grid.points() as u64;
        let ch = c.channels() as u64;
        let rs = real_size(self.precision);
        let prm_bytes = self.param_bytes(grid, arctan);
        let prm_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("field params"),
            contents: &prm_bytes,
            usage: wgpu::BufferUsages::STORAGE,
        });
        let tile = self.tile_points(ctx, c, budget_bytes).min(points);
        let vals_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("field values"),
            size: tile * ch * rs,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mask_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("field mask"),
            size: tile * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let uni_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("field uniforms"),
            size: std::mem::size_of::<ParamsRaw>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("field"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uni_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: prm_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: vals_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: mask_buf.as_entire_binding(),
                },
            ],
        });
        let staging = readback::Staging::new(ctx, "field readback", tile * (ch * rs + 4));
        let n_vals = (points * ch) as usize;
        let mut out_f32 = Vec::new();
        let mut out_f64 = Vec::new();
        match self.precision {
            Precision::F32 => out_f32.reserve_exact(n_vals),
            Precision::F64 => out_f64.reserve_exact(n_vals),
        }
        let mut valid = Vec::with_capacity(points as usize);
        let max_wg = ctx.limits.max_compute_workgroups_per_dimension;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut offset = 0u64;
        while offset < points {
            let count = tile.min(points - offset);
            let groups = count.div_ceil(u64::from(WORKGROUP)) as u32;
            let gx = groups.min(max_wg);
            let gy = groups.div_ceil(gx);
            let raw = ParamsRaw {
                links: grid.snake.links() as u32,
                ci: grid.commanded.first.index() as u32,
                cj: grid.commanded.second.index() as u32,
                code,
                row,
                nx: grid.x.n as u32,
                offset: offset as u32,
                count: count as u32,
                use_arctan: u32::from(arctan.is_some()),
                row_stride: gx * WORKGROUP,
                _pad: [0; 2],
            };
            ctx.queue
                .write_buffer(&uni_buf, 0, bytemuck::bytes_of(&raw));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("field"),
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("field"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            let vbytes = count * ch * rs;
            staging.copy_buffer(&mut enc, &vals_buf, 0, vbytes);
            staging.copy_buffer(&mut enc, &mask_buf, vbytes, count * 4);
            ctx.queue.submit([enc.finish()]);
            let bytes = staging.read(ctx, vbytes + count * 4)?;
            let (v, m) = bytes.split_at(vbytes as usize);
            match self.precision {
                Precision::F32 => {
                    out_f32.extend_from_slice(&bytemuck::pod_collect_to_vec::<u8, f32>(v))
                }
                Precision::F64 => {
                    out_f64.extend_from_slice(&bytemuck::pod_collect_to_vec::<u8, f64>(v))
                }
            }
            valid.extend(
                bytemuck::pod_collect_to_vec::<u8, u32>(m)
                    .iter()
                    .map(|&f| f != 0),
            );
            offset += count;
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Operation(format!("field pass: {e}")));
        }
        let mut values = match self.precision {
            Precision::F32 => Values::F32(out_f32),
            Precision::F64 => Values::F64(out_f64),
        };
        fill_masked(&mut values, &valid, ch as usize);
        Ok(Field {
            grid: grid.clone(),
            component: c,
            arctan,
            values,
            valid,
        })
    }
}

/// Masked means masked: every invalid point holds the CPU's fill, 0, in
/// all its `ch` channels, whatever the shader left there.
fn fill_masked(values: &mut Values, valid: &[bool], ch: usize) {
    for (p, _) in valid.iter().enumerate().filter(|(_, &ok)| !ok) {
        let range = p * ch..(p + 1) * ch;
        match values {
            Values::F32(v) => v[range].fill(0.0),
            Values::F64(v) => v[range].fill(0.0),
        }
    }
}
