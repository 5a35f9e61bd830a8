//! Rendering figures: [`render_png`] lays a [`Figure`] out
//! ([`crate::figure::layout`]), composites it in one wgpu render pass
//! ([`figure_pass`], `shaders/figure_pass.wgsl`) into an Rgba8Unorm
//! texture, reads it back and encodes a PNG whose text chunks carry the
//! snakephase version and the figure's metadata (the command line that made
//! it). [`svg::to_svg`] exports the same layout as SVG. The glyph atlas is
//! [`glyph_atlas`].

pub mod compare;
pub mod figure_pass;
pub mod gif;
pub mod glyph_atlas;
pub mod golden;
pub mod svg;

use thiserror::Error;

pub use figure_pass::{FigurePass, Image, RenderTimes};

use crate::figure::{layout, Figure};
use crate::gpu::{Context, GpuError};

/// Errors of rendering.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The output is larger than the device's largest texture.
    #[error("a {width}x{height} px figure exceeds this adapter's texture limit of {max} px per side (lower --scale or the figure size)")]
    TooLarge {
        /// Device px.
        width: u32,
        /// Device px.
        height: u32,
        /// The limit.
        max: u32,
    },
    /// The figure has more primitives than one vertex buffer of this adapter
    /// holds (thousands of contour levels, say).
    #[error("the figure needs a {bytes}-byte vertex buffer, over this adapter's limit of {max} bytes (draw fewer contour levels, lines or points)")]
    TooManyPrimitives {
        /// Bytes the vertices need (a lower bound when refused before building them).
        bytes: u64,
        /// The adapter's largest buffer, bytes.
        max: u64,
    },
    /// The GPU failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}

/// Renders a figure to pixels, with the time of each stage.
///
/// # Errors
/// See [`RenderError`].
pub fn render_rgba_timed(
    ctx: &Context,
    figure: &Figure,
) -> Result<(Image, RenderTimes), RenderError> {
    let t = std::time::Instant::now();
    let scene = layout::layout(figure);
    let layout_secs = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let pass = FigurePass::of(ctx);
    let pipeline_secs = t.elapsed().as_secs_f64();
    let (img, mut times) = pass.render(ctx, &scene)?;
    times.layout_secs += layout_secs;
    // Building the pipeline (shader compilation, first render on a context
    // only) is part of rendering.
    times.render_secs += pipeline_secs;
    Ok((img, times))
}

/// Renders a figure to pixels.
///
/// # Errors
/// See [`RenderError`].
pub fn render_rgba(ctx: &Context, figure: &Figure) -> Result<Image, RenderError> {
    render_rgba_timed(ctx, figure).map(|(i, _)| i)
}

/// [`encode_with`] with the build's provenance (version, commit) only.
///
/// # Errors
/// [`RenderError::Encode`].
pub(crate) fn encode(figure: &Figure, img: &Image) -> Result<Vec<u8>, RenderError> {
    encode_with(figure, img, &crate::export::Provenance::build())
}

/// PNG bytes of rendered pixels, with `Software` (snakephase version), the
/// figure's metadata and `provenance` (version, commit; adapter, backend,
/// driver, precision where known: [`Context::provenance`]) as text chunks,
/// and its resolution ([`Figure::dpi`]) as `pHYs`.
///
/// # Errors
/// [`RenderError::Encode`].
pub fn encode_with(
    figure: &Figure,
    img: &Image,
    provenance: &crate::export::Provenance,
) -> Result<Vec<u8>, RenderError> {
    let pairs = provenance.metadata_pairs();
    let text: Vec<(&str, String)> = figure
        .metadata
        .iter()
        .map(|(k, v)| (k.as_str(), v.clone()))
        .chain(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))
        .collect();
    crate::export::encode_png_dpi(img.width, img.height, &img.rgba, &text, Some(figure.dpi()))
        .map_err(|e| RenderError::Encode(format!("{e:#}")))
}

/// Renders a figure and returns the bytes of a PNG.
///
/// # Errors
/// See [`RenderError`].
pub fn render_png(ctx: &Context, figure: &Figure) -> Result<Vec<u8>, RenderError> {
    let img = render_rgba(ctx, figure)?;
    encode_with(figure, &img, &ctx.provenance())
}
