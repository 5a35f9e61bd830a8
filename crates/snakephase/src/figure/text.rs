//! Text markup and line layout with the embedded font
//! (`assets/fonts/DejaVuSans-subset.ttf`, Bitstream Vera / DejaVu licence in
//! `assets/fonts/LICENSE_DEJAVU`): Latin, Greek, math symbols, and
//! subscripts/superscripts as smaller, shifted runs.

use std::sync::OnceLock;

use ab_glyph::{Font as _, FontRef, GlyphId, PxScale, ScaleFont as _};

/// The embedded font file: DejaVu Sans subset to Latin-1, Greek, arrows,
/// super/subscript digits and common math symbols (61 KB).
pub const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");

/// The font family name written into SVG `<text>` elements.
pub const FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

/// Size of a sub- or superscript run relative to its base text.
pub const SCRIPT_SCALE: f32 = 0.7;
/// A subscript's baseline drop, in units of the base size.
pub const SUB_DROP: f32 = 0.22;
/// A superscript's baseline rise, in units of the base size.
pub const SUP_RISE: f32 = 0.38;

/// Logical pixels per inch of a figure: a figure `w` logical px wide is
/// `w / 100` in wide, as matplotlib's default 100 dpi.
pub const LOGICAL_DPI: f32 = 100.0;

/// The default base font size: 10 pt (matplotlib's default) at
/// [`LOGICAL_DPI`], as an em in logical px (13.9 px).
pub const DEFAULT_FONT_EM: f32 = 10.0 * LOGICAL_DPI / 72.0;

/// The ab_glyph scale that draws an em of `em_px` px. ab_glyph's
/// `PxScale` is the ascent−descent height, 1.164 em for DejaVu Sans, so a
/// `PxScale` of the em size would draw text 14 % smaller than CSS, SVG and
/// matplotlib at the same nominal size.
#[must_use]
pub(crate) fn em_scale(em_px: f32) -> PxScale {
    let ratio = font()
        .and_then(|f| f.units_per_em().map(|u| f.height_unscaled() / u))
        .unwrap_or(1.0);
    PxScale::from(em_px * ratio)
}

/// The parsed embedded font. It is checked by a unit test, so it cannot
/// fail at run time; `None` would only mean a corrupted build.
#[must_use]
pub(crate) fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// Baseline shift of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shift {
    /// Normal text.
    Normal,
    /// Subscript: smaller, lowered.
    Sub,
    /// Superscript: smaller, raised.
    Sup,
}

/// A run of text with one baseline shift.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// The characters.
    pub text: String,
    /// The shift.
    pub shift: Shift,
}

/// Splits markup into runs: `_x` / `^x` shift one character, `_{..}` /
/// `^{..}` a group, `\_` is a literal underscore. A `_` or `^` at the end is
/// drawn literally.
#[must_use]
pub fn parse_markup(s: &str) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    let push = |c: char, shift: Shift, runs: &mut Vec<Run>| match runs.last_mut() {
        Some(r) if r.shift == shift => r.text.push(c),
        _ => runs.push(Run {
            text: c.to_string(),
            shift,
        }),
    };
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '\\' && i + 1 < chars.len() && matches!(chars[i + 1], '_' | '^' | '\\') {
            push(chars[i + 1], Shift::Normal, &mut runs);
            i += 2;
            continue;
        }
        if (c == '_' || c == '^') && i + 1 < chars.len() {
            let shift = if c == '_' { Shift::Sub } else { Shift::Sup };
            if chars[i + 1] == '{' {
                if let Some(close) = chars[i + 2..].iter().position(|&x| x == '}') {
                    for &g in &chars[i + 2..i + 2 + close] {
                        push(g, shift, &mut runs);
                    }
                    i += close + 3;
                    continue;
                }
            } else {
                push(chars[i + 1], shift, &mut runs);
                i += 2;
                continue;
            }
        }
        push(c, Shift::Normal, &mut runs);
        i += 1;
    }
    runs
}

/// The markup with the shift marks removed (for SVG titles, file names).
#[must_use]
#[cfg(test)]
pub(crate) fn plain(s: &str) -> String {
    parse_markup(s).into_iter().map(|r| r.text).collect()
}

/// One glyph of a laid-out line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedGlyph {
    /// Glyph id in the embedded font.
    pub id: u16,
    /// Pixel size (em height) it is drawn at.
    pub size_px: f32,
    /// Pen x from the line's left end, px.
    pub x: f32,
    /// Baseline offset from the line's baseline, px, positive downward.
    pub y: f32,
}

/// A laid-out line of text.
#[derive(Clone, Debug, PartialEq)]
pub struct LineLayout {
    /// The glyphs.
    pub glyphs: Vec<PlacedGlyph>,
    /// Advance width, px.
    pub width: f32,
    /// Ascent of the base size above the baseline, px.
    pub ascent: f32,
    /// Descent of the base size below the baseline, px (positive).
    pub descent: f32,
}

/// Lays out one line of markup with an em of `size_px` px, with kerning. Characters the
/// font lacks are drawn as its `.notdef` box.
#[must_use]
pub fn layout_line(markup: &str, size_px: f32) -> LineLayout {
    let Some(font) = font() else {
        return LineLayout {
            glyphs: Vec::new(),
            width: 0.0,
            ascent: 0.0,
            descent: 0.0,
        };
    };
    let base = font.as_scaled(em_scale(size_px));
    let mut glyphs = Vec::new();
    let mut pen = 0.0f32;
    let mut prev: Option<(GlyphId, f32)> = None;
    for run in parse_markup(markup) {
        let (size, dy) = match run.shift {
            Shift::Normal => (size_px, 0.0),
            Shift::Sub => (size_px * SCRIPT_SCALE, size_px * SUB_DROP),
            Shift::Sup => (size_px * SCRIPT_SCALE, -size_px * SUP_RISE),
        };
        let sf = font.as_scaled(em_scale(size));
        for c in run.text.chars() {
            let id = font.glyph_id(c);
            if let Some((p, psize)) = prev {
                if (psize - size).abs() < 1e-3 {
                    pen += sf.kern(p, id);
                }
            }
            glyphs.push(PlacedGlyph {
                id: id.0,
                size_px: size,
                x: pen,
                y: dy,
            });
            pen += sf.h_advance(id);
            prev = Some((id, size));
        }
    }
    LineLayout {
        glyphs,
        width: pen,
        ascent: base.ascent(),
        descent: -base.descent(),
    }
}

/// The cap height of the font at an em of `size_px` (height of "H", 0.729
/// em in DejaVu Sans), for centring
/// text vertically on a point.
#[must_use]
pub(crate) fn cap_height(size_px: f32) -> f32 {
    0.729 * size_px
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_parses_and_has_greek_and_subscripts() {
        let f = font().expect("embedded font must parse");
        for c in "αθξπ₁₂−ΔΩ".chars() {
            assert_ne!(f.glyph_id(c).0, 0, "font lacks {c}");
        }
    }

    #[test]
    fn markup_runs() {
        let r = parse_markup("dA_θ");
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].text, "dA");
        assert_eq!(
            r[1],
            Run {
                text: "θ".into(),
                shift: Shift::Sub
            }
        );
        let r = parse_markup("ξ_{xy}^2 a\\_b");
        assert_eq!(r[1].text, "xy");
        assert_eq!(r[2].shift, Shift::Sup);
        assert_eq!(r[3].text, " a_b");
        assert_eq!(plain("α_1"), "α1");
        assert_eq!(parse_markup("x_").len(), 1);
    }

    #[test]
    fn size_is_the_em_as_in_css_and_matplotlib() {
        // DejaVu Sans: "M" advances 0.863 em; at a 100 px em it is 86.3 px
        // wide, as a browser draws `font-size: 100px`.
        let l = layout_line("M", 100.0);
        assert!((l.width - 86.3).abs() < 0.2, "{}", l.width);
        assert!((DEFAULT_FONT_EM - 13.89).abs() < 0.01);
    }

    #[test]
    fn subscripts_are_smaller_and_lower() {
        let l = layout_line("α_1", 20.0);
        assert_eq!(l.glyphs.len(), 2);
        assert!((l.glyphs[1].size_px - 14.0).abs() < 1e-4);
        assert!(l.glyphs[1].y > 0.0);
        assert!(l.width > 10.0 && l.width < 30.0);
    }
}
