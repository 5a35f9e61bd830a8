//! Text markup and line layout with the embedded font
//! (`assets/fonts/DejaVuSans-subset.ttf`, Bitstream Vera / DejaVu licence in
//! `assets/fonts/LICENSE_DEJAVU`): Latin, Greek, math symbols, and
//! subscripts/superscripts as smaller, shifted runs.

use std::sync::OnceLock;

use ab_glyph::{Font as _, FontRef, GlyphId, ScaleFont as _};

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

/// The parsed embedded font. It is checked by a unit test, so it cannot
/// fail at run time; `None` would only mean a corrupted build.
#[must_use]
pub fn font() -> Option<&'static FontRef<'static>> {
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
pub fn plain(s: &str) -> String {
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

/// Lays out one line of markup at `size_px`, with kerning. Characters the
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
    let base = font.as_scaled(size_px);
    let mut glyphs = Vec::new();
    let mut pen = 0.0f32;
    let mut prev: Option<(GlyphId, f32)> = None;
    for run in parse_markup(markup) {
        let (size, dy) = match run.shift {
            Shift::Normal => (size_px, 0.0),
            Shift::Sub => (size_px * SCRIPT_SCALE, size_px * SUB_DROP),
            Shift::Sup => (size_px * SCRIPT_SCALE, -size_px * SUP_RISE),
        };
        let sf = font.as_scaled(size);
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

/// The cap height of the font at `size_px` (height of "H"), for centring
/// text vertically on a point.
#[must_use]
pub fn cap_height(size_px: f32) -> f32 {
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
    fn subscripts_are_smaller_and_lower() {
        let l = layout_line("α_1", 20.0);
        assert_eq!(l.glyphs.len(), 2);
        assert!((l.glyphs[1].size_px - 14.0).abs() < 1e-4);
        assert!(l.glyphs[1].y > 0.0);
        assert!(l.width > 10.0 && l.width < 30.0);
    }
}
