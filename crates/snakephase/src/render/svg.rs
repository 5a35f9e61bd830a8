//! SVG export of the same laid-out [`Scene`] the GPU draws: vector lines,
//! discs and triangles, real `<text>` (subscripts as `<tspan>`s with a
//! baseline shift), heat maps and colorbars embedded as base64 PNG images
//! coloured on the CPU by [`Colormap::eval`], the twin of the shader's
//! lookup. The bundled font is embedded as a base64 `@font-face`, so the
//! text has the PNG's face and size (`font-size` is the em, as the PNG's
//! text size) in any viewer. Meant for papers.

use std::fmt::Write as _;

use crate::figure::layout::{layout, Cap, Item, Rect, Scene};
use crate::figure::text::{
    parse_markup, Shift, FONT_BYTES, FONT_FAMILY, SCRIPT_SCALE, SUB_DROP, SUP_RISE,
};
use crate::figure::{Anchor, Colormap, Figure, Rgba, ScalarGrid};

/// The SVG document of a figure (device-pixel units, so `--scale` changes
/// the nominal size only), with the build's provenance (version, commit)
/// in its `<metadata>`.
#[must_use]
pub fn to_svg(figure: &Figure) -> String {
    to_svg_with(figure, &crate::export::Provenance::build())
}

/// [`to_svg`] with `provenance` (adapter, backend, driver, precision where
/// known) after the figure's own metadata.
#[must_use]
pub fn to_svg_with(figure: &Figure, provenance: &crate::export::Provenance) -> String {
    let scene = layout(figure);
    let mut meta = figure.metadata.clone();
    meta.extend(provenance.metadata_pairs());
    scene_to_svg(&scene, &meta)
}

/// The family name of the embedded `@font-face` (the bundled DejaVu Sans
/// subset), tried before the system's fonts.
pub const EMBEDDED_FAMILY: &str = "snakephase DejaVu Sans";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn f(v: f32) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn fill_attr(c: Rgba) -> String {
    if c.0[3] == 255 {
        format!("fill=\"{}\"", c.hex())
    } else {
        format!(
            "fill=\"{}\" fill-opacity=\"{:.3}\"",
            c.hex(),
            f32::from(c.0[3]) / 255.0
        )
    }
}

/// The SVG of a scene; `metadata` goes into a `<metadata>` element.
#[must_use]
pub(crate) fn scene_to_svg(scene: &Scene, metadata: &[(String, String)]) -> String {
    let mut o = String::new();
    let (w, h) = (scene.width, scene.height);
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">"
    );
    let _ = write!(o, "<metadata>snakephase {}", env!("CARGO_PKG_VERSION"));
    for (k, v) in metadata {
        let _ = write!(o, "\n{}: {}", esc(k), esc(v));
    }
    let _ = writeln!(o, "</metadata>");
    if scene.items.iter().any(|i| matches!(i, Item::Text { .. })) {
        let _ = writeln!(
            o,
            "<defs><style>@font-face {{ font-family: \"{EMBEDDED_FAMILY}\"; src: url(data:font/ttf;base64,{}) format(\"truetype\"); }}</style></defs>",
            base64(FONT_BYTES)
        );
    }
    let _ = writeln!(
        o,
        "<rect width=\"{w}\" height=\"{h}\" {}/>",
        fill_attr(scene.background)
    );
    let mut clips = Clips::default();
    let mut clip_ref = |c: &Option<Rect>, o: &mut String| clips.reference(c, o);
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
                let cr = clip_ref(&Some(*rect), &mut o);
                heatmap(&mut o, &cr, *rect, grid, *colormap, *range, (*u, *v));
            }
            Item::Colorbar { rect, colormap } => colorbar(&mut o, *rect, *colormap),
            Item::Line {
                points,
                width,
                color,
                dash,
                cap,
                clip,
            } => {
                let cr = clip_ref(clip, &mut o);
                let pts: Vec<String> = points
                    .iter()
                    .map(|p| format!("{},{}", f(p[0]), f(p[1])))
                    .collect();
                let da = dash
                    .map(|(a, b)| format!(" stroke-dasharray=\"{},{}\"", f(a), f(b)))
                    .unwrap_or_default();
                let (lc, lj) = match cap {
                    Cap::Round => ("round", "round"),
                    Cap::Butt => ("butt", "miter"),
                };
                let _ = writeln!(
                    o,
                    "<polyline{cr} points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-opacity=\"{:.3}\" stroke-width=\"{}\" stroke-linecap=\"{lc}\" stroke-linejoin=\"{lj}\"{da}/>",
                    pts.join(" "),
                    color.hex(),
                    f32::from(color.0[3]) / 255.0,
                    f(*width)
                );
            }
            Item::Disc {
                center,
                radius,
                color,
                clip,
            } => {
                let cr = clip_ref(clip, &mut o);
                let _ = writeln!(
                    o,
                    "<circle{cr} cx=\"{}\" cy=\"{}\" r=\"{}\" {}/>",
                    f(center[0]),
                    f(center[1]),
                    f(*radius),
                    fill_attr(*color)
                );
            }
            Item::Triangle { pts, color, clip } => {
                let cr = clip_ref(clip, &mut o);
                let p: Vec<String> = pts
                    .iter()
                    .map(|p| format!("{},{}", f(p[0]), f(p[1])))
                    .collect();
                let _ = writeln!(
                    o,
                    "<polygon{cr} points=\"{}\" {}/>",
                    p.join(" "),
                    fill_attr(*color)
                );
            }
            Item::Rect { rect, color, clip } => {
                let cr = clip_ref(clip, &mut o);
                let _ = writeln!(
                    o,
                    "<rect{cr} x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {}/>",
                    f(rect.x0),
                    f(rect.y0),
                    f(rect.w()),
                    f(rect.h()),
                    fill_attr(*color)
                );
            }
            Item::Text {
                pos,
                text,
                size,
                color,
                anchor,
                rotated,
            } => text_svg(&mut o, *pos, text, *size, *color, *anchor, *rotated),
        }
    }
    o.push_str("</svg>\n");
    o
}

/// A PNG of the grid nodes a heat map shows, coloured on the CPU, at most
/// 1024 nodes per side; returns (png, first col, last col, top row, bottom row).
fn heatmap_png(
    g: &ScalarGrid,
    cmap: Colormap,
    range: (f32, f32),
    u: (f32, f32),
    v: (f32, f32),
) -> (Vec<u8>, usize, usize, usize, usize) {
    let a = (u.0.floor().max(0.0) as usize).min(g.nx - 1);
    let b = (u.1.ceil().max(0.0) as usize).min(g.nx - 1);
    let top = (v.0.ceil().max(0.0) as usize).min(g.ny - 1);
    let bottom = (v.1.floor().max(0.0) as usize).min(g.ny - 1);
    let lut = cmap.lut();
    let (w, h) = (b - a + 1, top - bottom + 1);
    let mut rgba = Vec::with_capacity(w * h * 4);
    for iy in (bottom..=top).rev() {
        for ix in a..=b {
            let i = iy * g.nx + ix;
            let c = if g.valid[i] {
                Colormap::eval(&lut, (g.values[i] - range.0) / (range.1 - range.0))
            } else {
                Rgba::MASKED.0
            };
            rgba.extend_from_slice(&c);
        }
    }
    let png = crate::export::encode_png(w as u32, h as u32, &rgba, &[]).unwrap_or_default();
    (png, a, b, top, bottom)
}

/// Standard base64 (RFC 4648) with padding.
#[must_use]
pub(crate) fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        o.push(T[(n >> 18) as usize & 63] as char);
        o.push(T[(n >> 12) as usize & 63] as char);
        o.push(if c.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        o.push(if c.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    o
}

#[cfg(test)]
mod tests {
    use super::base64;

    #[test]
    fn base64_rfc4648_vectors() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }
}

/// One clip path per distinct clip rectangle, written on first use.
#[derive(Default)]
struct Clips {
    rects: Vec<Rect>,
}

impl Clips {
    /// The ` clip-path` attribute of `c` (empty for none), writing its
    /// `<clipPath>` to `o` the first time.
    fn reference(&mut self, c: &Option<Rect>, o: &mut String) -> String {
        let Some(c) = c else { return String::new() };
        let clips = &mut self.rects;
        let i = clips.iter().position(|x| x == c).unwrap_or_else(|| {
            clips.push(*c);
            let _ = writeln!(
                o,
                "<clipPath id=\"c{}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
                clips.len() - 1,
                f(c.x0),
                f(c.y0),
                f(c.w()),
                f(c.h())
            );
            clips.len() - 1
        });
        format!(" clip-path=\"url(#c{i})\"")
    }
}

/// A heat map as an embedded PNG of its visible nodes, clipped by `cr`.
/// `(u, v)` are the fractional column and row indices at the edges of
/// `rect` (see `Item::Heatmap`).
fn heatmap(
    o: &mut String,
    cr: &str,
    rect: Rect,
    grid: &ScalarGrid,
    colormap: Colormap,
    range: (f32, f32),
    (u, v): ((f32, f32), (f32, f32)),
) {
    let (png, a, b, top, bottom) = heatmap_png(grid, colormap, range, u, v);
    let ppu_x = rect.w() / (u.1 - u.0).max(1e-6);
    let ppu_y = rect.h() / (v.0 - v.1).max(1e-6);
    let x = rect.x0 + (a as f32 - 0.5 - u.0) * ppu_x;
    let y = rect.y0 + (v.0 - top as f32 - 0.5) * ppu_y;
    let _ = writeln!(
        o,
        "<image{cr} x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" xlink:href=\"data:image/png;base64,{}\"/>",
        f(x),
        f(y),
        f((b - a + 1) as f32 * ppu_x),
        f((top - bottom + 1) as f32 * ppu_y),
        base64(&png)
    );
}

/// A colorbar as an embedded 1 × 256 PNG of its colormap.
fn colorbar(o: &mut String, rect: Rect, colormap: Colormap) {
    let lut = colormap.lut();
    let mut rgba = Vec::with_capacity(256 * 4);
    for i in (0..256).rev() {
        rgba.extend_from_slice(&Colormap::eval(&lut, i as f32 / 255.0));
    }
    let png = crate::export::encode_png(1, 256, &rgba, &[]).unwrap_or_default();
    let _ = writeln!(
        o,
        "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" xlink:href=\"data:image/png;base64,{}\"/>",
        f(rect.x0),
        f(rect.y0),
        f(rect.w()),
        f(rect.h()),
        base64(&png)
    );
}

/// One line of text with its sub- and superscript runs as shifted tspans.
fn text_svg(
    o: &mut String,
    pos: [f32; 2],
    text: &str,
    size: f32,
    color: Rgba,
    anchor: Anchor,
    rotated: bool,
) {
    let ta = match anchor {
        Anchor::Left => "start",
        Anchor::Center => "middle",
        Anchor::Right => "end",
    };
    let rot = if rotated {
        format!(" transform=\"rotate(-90 {} {})\"", f(pos[0]), f(pos[1]))
    } else {
        String::new()
    };
    let _ = write!(
        o,
        "<text x=\"{}\" y=\"{}\" font-family=\"'{EMBEDDED_FAMILY}', {FONT_FAMILY}\" font-size=\"{}\" text-anchor=\"{ta}\" {}{rot}>",
        f(pos[0]),
        f(pos[1]),
        f(size),
        fill_attr(color)
    );
    // Shifts are written as dy so they work in every SVG viewer.
    let mut level = 0.0f32;
    for run in parse_markup(text) {
        let (target, fs) = match run.shift {
            Shift::Normal => (0.0, size),
            Shift::Sub => (SUB_DROP * size, size * SCRIPT_SCALE),
            Shift::Sup => (-SUP_RISE * size, size * SCRIPT_SCALE),
        };
        let dy = target - level;
        level = target;
        let _ = write!(
            o,
            "<tspan dy=\"{}\" font-size=\"{}\">{}</tspan>",
            f(dy),
            f(fs),
            esc(&run.text)
        );
    }
    let _ = writeln!(o, "</text>");
}
