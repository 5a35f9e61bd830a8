//! Uploads of the figure pass: sampled textures (glyph atlas, colormap
//! LUT, heat-map fields) written through the queue.

use crate::figure::ScalarGrid;
use crate::gpu::Context;

/// A `width × height` texture of `format` holding `bytes` (rows of
/// `width × bytes_per_texel` bytes, tightly packed), bindable for sampling.
pub(super) fn texture(
    ctx: &Context,
    label: &str,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    bytes: &[u8],
    bytes_per_texel: u32,
) -> wgpu::TextureView {
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let t = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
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
            bytes_per_row: Some(width * bytes_per_texel),
            rows_per_image: Some(height),
        },
        size,
    );
    t.create_view(&wgpu::TextureViewDescriptor::default())
}

/// A 2×2 all-masked field texture for batches without a heat map.
pub(super) fn empty_field_texture(ctx: &Context) -> wgpu::TextureView {
    texture(
        ctx,
        "no field",
        2,
        2,
        wgpu::TextureFormat::Rg32Float,
        bytemuck::cast_slice(&[0f32; 8]),
        8,
    )
}

/// (value, valid) texels of a grid, decimated by whole strides when it
/// exceeds the device's texture limit `max` on a side; rows in parallel.
pub(super) fn field_texels(g: &ScalarGrid, max: u32) -> (u32, u32, Vec<f32>) {
    use rayon::prelude::*;
    let stride = |n: usize| n.div_ceil(max as usize).max(1);
    let (sx, sy) = (stride(g.nx), stride(g.ny));
    let (w, h) = (g.nx.div_ceil(sx), g.ny.div_ceil(sy));
    let mut out = vec![0f32; w * h * 2];
    out.par_chunks_mut(2 * w)
        .with_min_len(16)
        .enumerate()
        .for_each(|(r, row)| {
            let base = r * sy * g.nx;
            for (c, texel) in row.chunks_exact_mut(2).enumerate() {
                let i = base + c * sx;
                texel[0] = g.values[i];
                texel[1] = if g.valid[i] { 1.0 } else { 0.0 };
            }
        });
    (w as u32, h as u32, out)
}
