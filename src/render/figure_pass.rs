//! The figure render pass (`shaders/render_figure.wgsl`): one pipeline that
//! draws every primitive of a [`Scene`] as an analytically anti-aliased quad
//! into an Rgba8Unorm texture (a format and path that lavapipe and
//! llvmpipe/GLES both support: no storage textures, no MSAA, no filtering
//! of float textures — field and atlas are read with `textureLoad`).

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::glyph_atlas::GlyphAtlas;
use super::RenderError;
use crate::figure::layout::{dashes, Cap, Item, Rect, Scene};
use crate::figure::{Colormap, Rgba, ScalarGrid};
use crate::gpu::Context;

const FIGURE_WGSL: &str = include_str!("../../shaders/render_figure.wgsl");
const COLORMAP_WGSL: &str = include_str!("../../shaders/shared/colormap.wgsl");

/// The full WGSL of the pass: the shared colormap lookup joined in front.
#[must_use]
pub fn shader_source() -> String {
    format!("{COLORMAP_WGSL}\n{FIGURE_WGSL}")
}

/// The render target format.
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

const KIND_RECT: u32 = 0;
const KIND_SEGMENT: u32 = 1;
const KIND_DISC: u32 = 2;
const KIND_TRIANGLE: u32 = 3;
const KIND_GLYPH: u32 = 4;
const KIND_HEATMAP: u32 = 5;
const KIND_COLORBAR: u32 = 6;

/// Mirrors `VertexIn` in the shader.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Vertex {
    pos: [f32; 2],
    uv: [f32; 2],
    kind: u32,
    color: [u8; 4],
    a: [f32; 4],
    b: [f32; 4],
}

/// Mirrors `Globals` in the shader.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct GlobalsRaw {
    size_px: [f32; 2],
    _pad: [f32; 2],
    masked_color: [f32; 4],
}

/// A run of vertices drawn with one field bind group and one scissor.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Batch {
    field: usize,
    clip: Option<Rect>,
    first: u32,
    count: u32,
}

/// Vertices and batches of a scene, plus the heat-map grids and colormaps
/// they refer to. Pure CPU work (the "draw data").
struct DrawData {
    vertices: Vec<Vertex>,
    batches: Vec<Batch>,
    fields: Vec<std::sync::Arc<ScalarGrid>>,
    colormaps: Vec<Colormap>,
}

struct Builder {
    vertices: Vec<Vertex>,
    batches: Vec<Batch>,
    field: usize,
}

impl Builder {
    fn start(&mut self, field: usize, clip: Option<Rect>) {
        let first = self.vertices.len() as u32;
        match self.batches.last_mut() {
            Some(b) if b.field == field && b.clip == clip => {}
            _ => self.batches.push(Batch {
                field,
                clip,
                first,
                count: 0,
            }),
        }
        self.field = field;
    }

    fn finish(&mut self) {
        if let Some(b) = self.batches.last_mut() {
            b.count = self.vertices.len() as u32 - b.first;
        }
    }

    /// A quad from four corners (in order around) and their uvs.
    fn quad(
        &mut self,
        c: [[f32; 2]; 4],
        uv: [[f32; 2]; 4],
        kind: u32,
        color: Rgba,
        a: [f32; 4],
        b: [f32; 4],
    ) {
        for i in [0usize, 1, 2, 0, 2, 3] {
            self.vertices.push(Vertex {
                pos: c[i],
                uv: uv[i],
                kind,
                color: color.0,
                a,
                b,
            });
        }
    }

    fn rect_quad(&mut self, r: Rect, grow: f32, kind: u32, color: Rgba, a: [f32; 4], b: [f32; 4]) {
        let c = [
            [r.x0 - grow, r.y0 - grow],
            [r.x1 + grow, r.y0 - grow],
            [r.x1 + grow, r.y1 + grow],
            [r.x0 - grow, r.y1 + grow],
        ];
        self.quad(c, [[0.0; 2]; 4], kind, color, a, b);
    }

    fn segment(&mut self, p: [f32; 2], q: [f32; 2], width: f32, color: Rgba, cap: Cap) {
        let hw = 0.5 * width;
        let d = [q[0] - p[0], q[1] - p[1]];
        let len = d[0].hypot(d[1]);
        let (t, n) = if len > 1e-6 {
            ([d[0] / len, d[1] / len], [-d[1] / len, d[0] / len])
        } else {
            ([1.0, 0.0], [0.0, 1.0])
        };
        let e = hw + 1.0;
        let ext = if cap == Cap::Round { e } else { 1.0 };
        let c = [
            [p[0] - t[0] * ext + n[0] * e, p[1] - t[1] * ext + n[1] * e],
            [q[0] + t[0] * ext + n[0] * e, q[1] + t[1] * ext + n[1] * e],
            [q[0] + t[0] * ext - n[0] * e, q[1] + t[1] * ext - n[1] * e],
            [p[0] - t[0] * ext - n[0] * e, p[1] - t[1] * ext - n[1] * e],
        ];
        let butt = if cap == Cap::Butt { 1.0 } else { 0.0 };
        self.quad(
            c,
            [[0.0; 2]; 4],
            KIND_SEGMENT,
            color,
            [p[0], p[1], q[0], q[1]],
            [hw, butt, 0.0, 0.0],
        );
    }
}

impl DrawData {
    #[allow(clippy::too_many_lines)]
    fn build(scene: &Scene, atlas: &GlyphAtlas, max_texture: u32) -> Self {
        let mut fields: Vec<std::sync::Arc<ScalarGrid>> = Vec::new();
        let mut colormaps: Vec<Colormap> = Vec::new();
        let cmap_row = |c: Colormap, colormaps: &mut Vec<Colormap>| -> f32 {
            if let Some(i) = colormaps.iter().position(|x| *x == c) {
                i as f32
            } else {
                colormaps.push(c);
                (colormaps.len() - 1) as f32
            }
        };
        let mut bld = Builder {
            vertices: Vec::new(),
            batches: Vec::new(),
            field: 0,
        };
        for item in &scene.items {
            match item {
                Item::Heatmap {
                    rect,
                    grid,
                    colormap,
                    range,
                    u,
                    v,
                } => {
                    let idx = fields
                        .iter()
                        .position(|g| std::sync::Arc::ptr_eq(g, grid))
                        .unwrap_or_else(|| {
                            fields.push(grid.clone());
                            fields.len() - 1
                        });
                    bld.start(idx + 1, None);
                    let row = cmap_row(*colormap, &mut colormaps);
                    // Texture rows run upward in the data; v.0 is the top edge.
                    // Node indices of a decimated texture (see `field_texels`).
                    let sx = grid.nx.div_ceil(max_texture as usize).max(1) as f32;
                    let sy = grid.ny.div_ceil(max_texture as usize).max(1) as f32;
                    let (u, v) = ((u.0 / sx, u.1 / sx), (v.0 / sy, v.1 / sy));
                    let du = (u.1 - u.0) / rect.w().max(1e-3);
                    let dv = (v.0 - v.1) / rect.h().max(1e-3);
                    let c = [
                        [rect.x0, rect.y0],
                        [rect.x1, rect.y0],
                        [rect.x1, rect.y1],
                        [rect.x0, rect.y1],
                    ];
                    let uv = [[u.0, v.0], [u.1, v.0], [u.1, v.1], [u.0, v.1]];
                    bld.quad(
                        c,
                        uv,
                        KIND_HEATMAP,
                        Rgba::WHITE,
                        [range.0, range.1, row, 0.0],
                        [du.abs(), dv.abs(), 0.0, 0.0],
                    );
                }
                Item::Colorbar { rect, colormap } => {
                    bld.start(bld.field, None);
                    let row = cmap_row(*colormap, &mut colormaps);
                    let c = [
                        [rect.x0, rect.y0],
                        [rect.x1, rect.y0],
                        [rect.x1, rect.y1],
                        [rect.x0, rect.y1],
                    ];
                    let uv = [[0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]];
                    bld.quad(
                        c,
                        uv,
                        KIND_COLORBAR,
                        Rgba::WHITE,
                        [0.0, 0.0, row, 0.0],
                        [0.0; 4],
                    );
                }
                Item::Line {
                    points,
                    width,
                    color,
                    dash,
                    cap,
                    clip,
                } => {
                    bld.start(bld.field, *clip);
                    let parts = match dash {
                        Some((on, off)) => dashes(points, *on, *off),
                        None => vec![points.clone()],
                    };
                    for part in parts {
                        for w in part.windows(2) {
                            bld.segment(w[0], w[1], *width, *color, *cap);
                        }
                    }
                }
                Item::Disc {
                    center,
                    radius,
                    color,
                    clip,
                } => {
                    bld.start(bld.field, *clip);
                    let r = Rect {
                        x0: center[0] - radius,
                        y0: center[1] - radius,
                        x1: center[0] + radius,
                        y1: center[1] + radius,
                    };
                    bld.rect_quad(
                        r,
                        1.0,
                        KIND_DISC,
                        *color,
                        [center[0], center[1], *radius, 0.0],
                        [0.0; 4],
                    );
                }
                Item::Triangle { pts, color, clip } => {
                    bld.start(bld.field, *clip);
                    let r = Rect {
                        x0: pts.iter().map(|p| p[0]).fold(f32::INFINITY, f32::min),
                        y0: pts.iter().map(|p| p[1]).fold(f32::INFINITY, f32::min),
                        x1: pts.iter().map(|p| p[0]).fold(f32::NEG_INFINITY, f32::max),
                        y1: pts.iter().map(|p| p[1]).fold(f32::NEG_INFINITY, f32::max),
                    };
                    bld.rect_quad(
                        r,
                        1.0,
                        KIND_TRIANGLE,
                        *color,
                        [pts[0][0], pts[0][1], pts[1][0], pts[1][1]],
                        [pts[2][0], pts[2][1], 0.0, 0.0],
                    );
                }
                Item::Rect { rect, color, clip } => {
                    bld.start(bld.field, *clip);
                    bld.rect_quad(
                        *rect,
                        1.0,
                        KIND_RECT,
                        *color,
                        [rect.x0, rect.y0, rect.x1, rect.y1],
                        [0.0; 4],
                    );
                }
                Item::Text {
                    pos,
                    text,
                    size,
                    color,
                    anchor,
                    rotated,
                } => {
                    bld.start(bld.field, None);
                    for q in atlas.quads(*pos, text, *size, *anchor, *rotated) {
                        let (w, h) = (q.slot.w as f32, q.slot.h as f32);
                        let (sx, sy) = (q.slot.x as f32, q.slot.y as f32);
                        let o = q.origin;
                        let (c, uv) = if q.rotated {
                            // Texel (u, v) sits at device (o.x + v, o.y − u).
                            (
                                [
                                    [o[0], o[1]],
                                    [o[0], o[1] - w],
                                    [o[0] + h, o[1] - w],
                                    [o[0] + h, o[1]],
                                ],
                                [[sx, sy], [sx + w, sy], [sx + w, sy + h], [sx, sy + h]],
                            )
                        } else {
                            (
                                [
                                    [o[0], o[1]],
                                    [o[0] + w, o[1]],
                                    [o[0] + w, o[1] + h],
                                    [o[0], o[1] + h],
                                ],
                                [[sx, sy], [sx + w, sy], [sx + w, sy + h], [sx, sy + h]],
                            )
                        };
                        bld.quad(c, uv, KIND_GLYPH, *color, [0.0; 4], [0.0; 4]);
                    }
                }
            }
            bld.finish();
        }
        bld.batches.retain(|b| b.count > 0);
        if colormaps.is_empty() {
            colormaps.push(Colormap::RED_BLUE);
        }
        Self {
            vertices: bld.vertices,
            batches: bld.batches,
            fields,
            colormaps,
        }
    }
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
            label: Some("render_figure"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render_figure globals"),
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
            label: Some("render_figure field"),
            entries: &[texture_entry(0)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render_figure"),
            bind_group_layouts: &[Some(&globals_layout), Some(&field_layout)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![
            0 => Float32x2, 1 => Float32x2, 2 => Uint32, 3 => Unorm8x4, 4 => Float32x4, 5 => Float32x4
        ];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("render_figure"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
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
                module: &module,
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
        });
        Self {
            pipeline,
            globals_layout,
            field_layout,
        }
    }

    /// Renders a scene and reads it back.
    ///
    /// # Errors
    /// [`RenderError::TooLarge`] beyond the device's texture limit,
    /// [`RenderError::Gpu`] if the device fails.
    #[allow(clippy::too_many_lines)]
    pub fn render(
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
        let atlas = GlyphAtlas::build(scene, max);
        let data = DrawData::build(scene, &atlas, max);
        let field_texels: Vec<(u32, u32, Vec<f32>)> =
            data.fields.iter().map(|g| field_texels(g, max)).collect();
        let mut times = RenderTimes {
            layout_secs: t0.elapsed().as_secs_f64(),
            ..RenderTimes::default()
        };
        let t1 = std::time::Instant::now();
        let device = &ctx.device;
        let tex =
            |label: &str, w: u32, h: u32, format: wgpu::TextureFormat, bytes: &[u8], bpp: u32| {
                let t = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: w,
                        height: h,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                ctx.queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &t,
                        mip_level: 0,
                        origin: wgpu::Origin3d::ZERO,
                        aspect: wgpu::TextureAspect::All,
                    },
                    bytes,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(w * bpp),
                        rows_per_image: Some(h),
                    },
                    wgpu::Extent3d {
                        width: w,
                        height: h,
                        depth_or_array_layers: 1,
                    },
                );
                t.create_view(&wgpu::TextureViewDescriptor::default())
            };
        let atlas_view = tex(
            "glyph atlas",
            atlas.width,
            atlas.height,
            wgpu::TextureFormat::R8Unorm,
            &atlas.pixels,
            1,
        );
        let lut: Vec<u8> = data
            .colormaps
            .iter()
            .flat_map(|c| c.lut().into_iter().flatten())
            .collect();
        let lut_view = tex(
            "colormaps",
            Colormap::LUT_SIZE as u32,
            data.colormaps.len() as u32,
            wgpu::TextureFormat::Rgba8Unorm,
            &lut,
            4,
        );
        let m = Rgba::MASKED.0;
        let globals = GlobalsRaw {
            size_px: [w as f32, h as f32],
            _pad: [0.0; 2],
            masked_color: [
                f32::from(m[0]) / 255.0,
                f32::from(m[1]) / 255.0,
                f32::from(m[2]) / 255.0,
                1.0,
            ],
        };
        let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("render_figure globals"),
            contents: bytemuck::bytes_of(&globals),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let globals_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("render_figure globals"),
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
        });
        // Field bind groups: index 0 is a 2×2 dummy for batches without a heat map.
        let mut field_views = vec![tex(
            "no field",
            2,
            2,
            wgpu::TextureFormat::Rg32Float,
            bytemuck::cast_slice(&[0f32; 8]),
            8,
        )];
        for (fw, fh, texels) in &field_texels {
            field_views.push(tex(
                "field",
                *fw,
                *fh,
                wgpu::TextureFormat::Rg32Float,
                bytemuck::cast_slice(texels),
                8,
            ));
        }
        let field_bgs: Vec<wgpu::BindGroup> = field_views
            .iter()
            .map(|v| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("render_figure field"),
                    layout: &self.field_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(v),
                    }],
                })
            })
            .collect();
        let target = device.create_texture(&wgpu::TextureDescriptor {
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
        let vbuf = (!data.vertices.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("render_figure vertices"),
                contents: bytemuck::cast_slice(&data.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let bg = scene.background.0;
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("render_figure"),
        });
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("render_figure"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target_view,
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
            if let Some(vbuf) = &vbuf {
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &globals_bg, &[]);
                pass.set_vertex_buffer(0, vbuf.slice(..));
                for b in &data.batches {
                    pass.set_bind_group(1, &field_bgs[b.field], &[]);
                    let (x0, y0, x1, y1) = match b.clip {
                        Some(c) => (
                            c.x0.floor().clamp(0.0, w as f32) as u32,
                            c.y0.floor().clamp(0.0, h as f32) as u32,
                            c.x1.ceil().clamp(0.0, w as f32) as u32,
                            c.y1.ceil().clamp(0.0, h as f32) as u32,
                        ),
                        None => (0, 0, w, h),
                    };
                    if x1 <= x0 || y1 <= y0 {
                        continue;
                    }
                    pass.set_scissor_rect(x0, y0, x1 - x0, y1 - y0);
                    pass.draw(b.first..b.first + b.count, 0..1);
                }
            }
        }
        let row_bytes = w * 4;
        let padded = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("figure readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue.submit([enc.finish()]);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu(crate::gpu::GpuError::Operation(e.to_string())))?;
        times.render_secs = t1.elapsed().as_secs_f64();
        let t2 = std::time::Instant::now();
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("figure readback"),
        });
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([enc.finish()]);
        let raw = ctx.map_and_read(&staging)?;
        let mut rgba = Vec::with_capacity((row_bytes * h) as usize);
        for row in raw.chunks_exact(padded as usize).take(h as usize) {
            rgba.extend_from_slice(&row[..row_bytes as usize]);
        }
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
}

/// (value, valid) texels of a grid, decimated by whole strides when it
/// exceeds the device's texture limit `max` on a side.
fn field_texels(g: &ScalarGrid, max: u32) -> (u32, u32, Vec<f32>) {
    let stride = |n: usize| n.div_ceil(max as usize).max(1);
    let (sx, sy) = (stride(g.nx), stride(g.ny));
    let (w, h) = (g.nx.div_ceil(sx), g.ny.div_ceil(sy));
    let mut out = Vec::with_capacity(w * h * 2);
    for iy in (0..g.ny).step_by(sy) {
        for ix in (0..g.nx).step_by(sx) {
            let i = iy * g.nx + ix;
            out.push(g.values[i]);
            out.push(if g.valid[i] { 1.0 } else { 0.0 });
        }
    }
    (w as u32, h as u32, out)
}
