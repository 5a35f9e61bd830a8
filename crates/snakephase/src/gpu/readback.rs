//! Reading GPU results back: a MAP_READ staging buffer that buffers and
//! textures are copied into, then mapped and copied out. Used by the field
//! pass (values and mask) and the figure pass (the rendered texture).

use super::{Context, GpuError};

/// A MAP_READ | COPY_DST buffer results are copied into.
#[derive(Debug)]
pub struct Staging {
    buffer: wgpu::Buffer,
}

/// Bytes per row of a texture copy: `row_bytes` rounded up to
/// `wgpu::COPY_BYTES_PER_ROW_ALIGNMENT`.
#[must_use]
pub(crate) fn padded_row_bytes(row_bytes: u32) -> u32 {
    row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

impl Staging {
    /// A staging buffer of `size` bytes.
    #[must_use]
    pub fn new(ctx: &Context, label: &str, size: u64) -> Self {
        Self {
            buffer: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        }
    }

    /// Records a copy of the first `len` bytes of `src` to byte `offset`.
    pub(crate) fn copy_buffer(
        &self,
        enc: &mut wgpu::CommandEncoder,
        src: &wgpu::Buffer,
        offset: u64,
        len: u64,
    ) {
        enc.copy_buffer_to_buffer(src, 0, &self.buffer, offset, len);
    }

    /// Records a copy of a whole `width × height` texture, rows padded to
    /// [`padded_row_bytes`] of `width × bytes_per_texel`.
    pub(crate) fn copy_texture(
        &self,
        enc: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        width: u32,
        height: u32,
        bytes_per_texel: u32,
    ) {
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row_bytes(width * bytes_per_texel)),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Maps the first `len` bytes (after the copies were submitted) and
    /// copies them out.
    ///
    /// # Errors
    /// [`GpuError::Operation`] if mapping fails or the device is lost.
    pub(crate) fn read(&self, ctx: &Context, len: u64) -> Result<Vec<u8>, GpuError> {
        ctx.map_and_read_range(&self.buffer, len)
    }

    /// Maps the first `len` bytes once submission `after` (the one holding
    /// the copies) has completed, hands the mapped bytes to `f` (no copy
    /// out), and unmaps. Later submissions keep running meanwhile.
    ///
    /// # Errors
    /// [`GpuError::Operation`] if mapping fails or the device is lost.
    pub(crate) fn read_with<R>(
        &self,
        ctx: &Context,
        len: u64,
        after: wgpu::SubmissionIndex,
        f: impl FnOnce(&[u8]) -> R,
    ) -> Result<R, GpuError> {
        let slice = self.buffer.slice(..len);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            // The receiver lives until recv() below returns.
            let _ = tx.send(r);
        });
        ctx.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(after),
                timeout: None,
            })
            .map_err(|e| GpuError::Operation(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Operation(e.to_string()))?
            .map_err(|e| GpuError::Operation(e.to_string()))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Operation(e.to_string()))?;
            f(&view)
        };
        self.buffer.unmap();
        Ok(out)
    }
}

/// The pixels of a `width × height` texture with `bytes_per_texel` bytes
/// per texel, rows top to bottom, tightly packed: copied out, submitted,
/// mapped and unpadded.
///
/// # Errors
/// [`GpuError::Operation`] if mapping fails or the device is lost.
pub(crate) fn read_texture(
    ctx: &Context,
    texture: &wgpu::Texture,
    width: u32,
    height: u32,
    bytes_per_texel: u32,
) -> Result<Vec<u8>, GpuError> {
    let row_bytes = width * bytes_per_texel;
    let padded = padded_row_bytes(row_bytes);
    let staging = Staging::new(
        ctx,
        "texture readback",
        u64::from(padded) * u64::from(height),
    );
    let mut enc = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("texture readback"),
        });
    staging.copy_texture(&mut enc, texture, width, height, bytes_per_texel);
    ctx.queue.submit([enc.finish()]);
    let raw = staging.read(ctx, staging.buffer.size())?;
    let mut out = Vec::with_capacity((row_bytes * height) as usize);
    for row in raw.chunks_exact(padded as usize).take(height as usize) {
        out.extend_from_slice(&row[..row_bytes as usize]);
    }
    Ok(out)
}
