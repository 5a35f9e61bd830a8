//! The figure render pass (`shaders/figure_pass.wgsl`): one pipeline that
//! draws every primitive of a [`Scene`] as an analytically anti-aliased quad
//! into an Rgba8Unorm texture (a format and path
//! that lavapipe and llvmpipe/GLES both support: no storage textures, no
//! MSAA, no texture filtering — images and atlas are read with
//! `textureLoad`). `draw` turns the scene into vertices and batches (heat
//! maps resampled to device pixels on the CPU by `heat`), `upload` makes the
//! textures, `gpu::readback` copies the result out. The pipeline is built
//! once per [`Context`] ([`FigurePass::of`]).
//!
//! A software rasteriser runs every branch of the fragment shader's switch
//! for every fragment, so each kind's branch is kept cheap (no texture
//! sampling loops: heat maps arrive as pixel images); then one pipeline,
//! compiled once, is faster than a pipeline per kind.

mod draw;
mod heat;
mod upload;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::glyph_atlas::GlyphAtlas;
use super::RenderError;
use crate::figure::layout::{Rect, Scene};
use crate::figure::Colormap;
use crate::gpu::{readback, Context, GpuError};
use draw::{Batch, DrawData, Vertex};
use heat::HeatImage;

const FIGURE_WGSL: &str = include_str!("../../../shaders/figure_pass.wgsl");
const COLORMAP_WGSL: &str = include_str!("../../../shaders/shared/colormap.wgsl");

/// The full WGSL of the pass: the shared colormap lookup joined in front.
#[must_use]
pub(crate) fn shader_source() -> String {
    format!("{COLORMAP_WGSL}\n{FIGURE_WGSL}")
}

/// The render target format.
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Mirrors `Globals` in the shader (a uniform: 16-byte aligned members).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct GlobalsRaw {
    size_px: [f32; 2],
    _pad: [f32; 2],
}

/// Rgba8 pixels of a rendered figure, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width × height × 4` bytes.
    pub rgba: Vec<u8>,
}

/// Time spent in each stage of one render, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderTimes {
    /// Layout and draw-data building on the CPU (contours included).
    pub layout_secs: f64,
    /// Pipeline creation (when timed by `render_rgba_timed`), uploads, the
    /// render pass, and waiting for it.
    pub render_secs: f64,
    /// Copying the texture out and mapping it.
    pub readback_secs: f64,
}

/// The figure pass: pipeline and layouts, built once per context.
#[derive(Debug)]
pub struct FigurePass {
    pipeline: wgpu::RenderPipeline,
    globals_layout: wgpu::BindGroupLayout,
    field_layout: wgpu::BindGroupLayout,
}

fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

impl FigurePass {
    /// Builds the pipeline.
    #[must_use]
    pub fn new(ctx: &Context) -> Self {
        let device = &ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("figure_pass"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("figure_pass globals"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                texture_entry(1),
                texture_entry(2),
            ],
        });
        let field_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("figure_pass field"),
            entries: &[texture_entry(0)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("figure_pass"),
            bind_group_layouts: &[Some(&globals_layout), Some(&field_layout)],
            immediate_size: 0,
        });
        let pipeline = build_pipeline(ctx, &module, &layout);
        Self {
            pipeline,
            globals_layout,
            field_layout,
        }
    }

    /// The pass of `ctx`, built on first use and kept in the context
    /// ([`Context::cached`]).
    #[must_use]
    pub fn of(ctx: &Context) -> std::sync::Arc<Self> {
        ctx.cached(Self::new)
    }

    /// Renders a scene and reads it back.
    ///
    /// # Errors
    /// [`RenderError::TooLarge`] beyond the device's texture limit,
    /// [`RenderError::Gpu`] if the device fails.
    pub(crate) fn render(
        &self,
        ctx: &Context,
        scene: &Scene,
    ) -> Result<(Image, RenderTimes), RenderError> {
        let t0 = std::time::Instant::now();
        let max = ctx.limits.max_texture_dimension_2d;
        let (w, h) = (scene.width, scene.height);
        if w > max || h > max || w == 0 || h == 0 {
            return Err(RenderError::TooLarge {
                width: w,
                height: h,
                max,
            });
        }
        // Every item is at least one quad: refuse before building vertices
        // that could not be uploaded, then check the exact size.
        let vertex_limit = ctx.limits.max_buffer_size.min(i32::MAX as u64);
        check_vertex_bytes(scene.items.len() as u64 * 6, vertex_limit)?;
        let atlas = GlyphAtlas::build(scene, max);
        let data = DrawData::build(scene, &atlas);
        check_vertex_bytes(data.vertices.len() as u64, vertex_limit)?;
        let mut times = RenderTimes {
            layout_secs: t0.elapsed().as_secs_f64(),
            ..RenderTimes::default()
        };
        let t1 = std::time::Instant::now();
        let globals_bg = self.globals(ctx, &atlas, &data.colormaps, (w, h));
        let field_bgs = self.image_bind_groups(ctx, &data.images);
        let target = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("figure"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let target_view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("figure_pass"),
            });
        let groups = BindGroups {
            globals: globals_bg,
            fields: field_bgs,
        };
        self.draw(ctx, &mut enc, &target_view, scene, &data, &groups);
        ctx.queue.submit([enc.finish()]);
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu(GpuError::Operation(e.to_string())))?;
        times.render_secs = t1.elapsed().as_secs_f64();
        let t2 = std::time::Instant::now();
        let rgba = readback::read_texture(ctx, &target, w, h, 4)?;
        times.readback_secs = t2.elapsed().as_secs_f64();
        Ok((
            Image {
                width: w,
                height: h,
                rgba,
            },
            times,
        ))
    }

    /// Group 0: the globals uniform, the glyph atlas and the colormap LUT
    /// (one row per colormap).
    fn globals(
        &self,
        ctx: &Context,
        atlas: &GlyphAtlas,
        colormaps: &[Colormap],
        (w, h): (u32, u32),
    ) -> wgpu::BindGroup {
        let atlas_view = upload::texture(
            ctx,
            "glyph atlas",
            atlas.width,
            atlas.height,
            wgpu::TextureFormat::R8Unorm,
            &atlas.pixels,
            1,
        );
        let lut: Vec<u8> = colormaps
            .iter()
            .flat_map(|c| c.lut().into_iter().flatten())
            .collect();
        let lut_view = upload::texture(
            ctx,
            "colormaps",
            Colormap::LUT_SIZE as u32,
            colormaps.len() as u32,
            wgpu::TextureFormat::Rgba8Unorm,
            &lut,
            4,
        );
        let globals = GlobalsRaw {
            size_px: [w as f32, h as f32],
            _pad: [0.0; 2],
        };
        let ubuf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("figure_pass globals"),
                contents: bytemuck::bytes_of(&globals),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("figure_pass globals"),
            layout: &self.globals_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&atlas_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&lut_view),
                },
            ],
        })
    }

    /// Group 1 per batch: index 0 is an empty image, k + 1 the texture of
    /// heat-map image `images[k]` (all Rgba8Unorm).
    fn image_bind_groups(&self, ctx: &Context, images: &[HeatImage]) -> Vec<wgpu::BindGroup> {
        let mut views = vec![upload::texture(
            ctx,
            "no heat map",
            1,
            1,
            wgpu::TextureFormat::Rgba8Unorm,
            &[0; 4],
            4,
        )];
        for img in images {
            views.push(upload::texture(
                ctx,
                "heat map",
                img.width,
                img.height,
                wgpu::TextureFormat::Rgba8Unorm,
                &img.rgba,
                4,
            ));
        }
        views
            .iter()
            .map(|v| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("figure_pass heat map"),
                    layout: &self.field_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(v),
                    }],
                })
            })
            .collect()
    }

    /// Records the render pass: clear to the background, then every batch
    /// with its field bind group and scissor.
    fn draw(
        &self,
        ctx: &Context,
        enc: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
        data: &DrawData,
        groups: &BindGroups,
    ) {
        let (w, h) = (scene.width, scene.height);
        let vbuf = (!data.vertices.is_empty()).then(|| {
            ctx.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("figure_pass vertices"),
                    contents: bytemuck::cast_slice(&data.vertices),
                    usage: wgpu::BufferUsages::VERTEX,
                })
        });
        let bg = scene.background.0;
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("figure_pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: f64::from(bg[0]) / 255.0,
                        g: f64::from(bg[1]) / 255.0,
                        b: f64::from(bg[2]) / 255.0,
                        a: f64::from(bg[3]) / 255.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let Some(vbuf) = &vbuf else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &groups.globals, &[]);
        pass.set_vertex_buffer(0, vbuf.slice(..));
        for b in &data.batches {
            let Some((x0, y0, x1, y1)) = scissor(b, w, h) else {
                continue;
            };
            pass.set_bind_group(1, &groups.fields[b.field], &[]);
            pass.set_scissor_rect(x0, y0, x1 - x0, y1 - y0);
            pass.draw(b.first..b.first + b.count, 0..1);
        }
    }
}

/// The render pipeline of the pass (`vs_main`, `fs_main`, alpha blending).
fn build_pipeline(
    ctx: &Context,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
) -> wgpu::RenderPipeline {
    let attrs = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32x2, 2 => Uint32, 3 => Unorm8x4, 4 => Float32x4, 5 => Float32x4
    ];
    ctx.device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("figure_pass"),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attrs,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: TARGET_FORMAT,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
}

/// The bind groups of one render: group 0 and one group 1 per field.
struct BindGroups {
    globals: wgpu::BindGroup,
    fields: Vec<wgpu::BindGroup>,
}

/// The scissor (x0, y0, x1, y1) of a batch on a `w × h` target: its clip
/// rectangle rounded outward and clamped; `None` when empty.
fn scissor(b: &Batch, w: u32, h: u32) -> Option<(u32, u32, u32, u32)> {
    let (x0, y0, x1, y1) = match b.clip {
        Some(c) => clamp_rect(c, w, h),
        None => (0, 0, w, h),
    };
    (x1 > x0 && y1 > y0).then_some((x0, y0, x1, y1))
}

fn clamp_rect(c: Rect, w: u32, h: u32) -> (u32, u32, u32, u32) {
    (
        c.x0.floor().clamp(0.0, w as f32) as u32,
        c.y0.floor().clamp(0.0, h as f32) as u32,
        c.x1.ceil().clamp(0.0, w as f32) as u32,
        c.y1.ceil().clamp(0.0, h as f32) as u32,
    )
}

/// `Ok` when `vertices` vertices fit in a buffer of `max` bytes, else
/// [`RenderError::TooManyPrimitives`] (never a device validation panic).
fn check_vertex_bytes(vertices: u64, max: u64) -> Result<(), RenderError> {
    let bytes = vertices.saturating_mul(std::mem::size_of::<draw::Vertex>() as u64);
    if bytes > max {
        Err(RenderError::TooManyPrimitives { bytes, max })
    } else {
        Ok(())
    }
}
