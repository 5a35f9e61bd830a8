//! The glyph atlas: every (glyph, pixel size) a scene's texts use,
//! rasterised once with ab_glyph into one R8 coverage texture (shelf
//! packing), and the placement of text as glyph quads on whole pixels so
//! that each device pixel maps to exactly one atlas texel (sharp text, the
//! same bytes on every run).

use std::collections::BTreeMap;

use ab_glyph::{point, Font as _, GlyphId};

use crate::figure::layout::{Item, Scene};
use crate::figure::text::{em_scale, font, layout_line};
use crate::figure::Anchor;

/// Key of a rasterised glyph: id and size in 1/64 px.
type Key = (u16, u32);

fn key(id: u16, size_px: f32) -> Key {
    (id, (size_px * 64.0).round() as u32)
}

/// One glyph's place in the atlas and its offset from the pen position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    /// Left texel.
    pub x: u32,
    /// Top texel.
    pub y: u32,
    /// Width, texels.
    pub w: u32,
    /// Height, texels.
    pub h: u32,
    /// Bitmap left relative to the pen, px.
    pub left: i32,
    /// Bitmap top relative to the baseline, px (negative above it).
    pub top: i32,
}

/// A coverage atlas (one byte per texel, row-major).
#[derive(Clone, Debug, Default)]
pub struct GlyphAtlas {
    /// Width, texels.
    pub width: u32,
    /// Height, texels.
    pub height: u32,
    /// Coverage bytes.
    pub pixels: Vec<u8>,
    slots: BTreeMap<Key, Slot>,
}

/// A glyph quad in device pixels: bitmap rectangle corners in the text's
/// local frame mapped to the device, and its atlas slot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphQuad {
    /// Device position of the bitmap's top-left texel corner.
    pub origin: [f32; 2],
    /// Whether the text is rotated 90° counter-clockwise.
    pub rotated: bool,
    /// Atlas slot.
    pub slot: Slot,
}

impl GlyphAtlas {
    /// Rasterises every glyph of the scene's texts. `max_width` bounds the
    /// atlas width (the device's texture limit).
    #[must_use]
    pub fn build(scene: &Scene, max_width: u32) -> Self {
        let mut keys = BTreeMap::new();
        for item in &scene.items {
            if let Item::Text { text, size, .. } = item {
                for g in layout_line(text, *size).glyphs {
                    keys.insert(key(g.id, g.size_px), g.size_px);
                }
            }
        }
        let mut atlas = Self {
            width: max_width.clamp(64, 1024),
            height: 1,
            pixels: Vec::new(),
            slots: BTreeMap::new(),
        };
        let Some(font) = font() else {
            return atlas;
        };
        let mut bitmaps = Vec::new();
        for (&k, &size) in &keys {
            let glyph = GlyphId(k.0).with_scale_and_position(em_scale(size), point(0.0, 0.0));
            if let Some(og) = font.outline_glyph(glyph) {
                let b = og.px_bounds();
                let (w, h) = (b.width() as u32, b.height() as u32);
                let mut px = vec![0u8; (w * h) as usize];
                og.draw(|x, y, c| {
                    if x < w && y < h {
                        px[(y * w + x) as usize] = (c.clamp(0.0, 1.0) * 255.0).round() as u8;
                    }
                });
                bitmaps.push((k, w, h, b.min.x as i32, b.min.y as i32, px));
            }
        }
        // Shelf packing in key order (deterministic), 1 texel of padding.
        let (mut x, mut y, mut shelf) = (1u32, 1u32, 0u32);
        let mut placed = Vec::new();
        for (k, w, h, left, top, px) in bitmaps {
            if x + w + 1 > atlas.width {
                x = 1;
                y += shelf + 1;
                shelf = 0;
            }
            placed.push((
                k,
                Slot {
                    x,
                    y,
                    w,
                    h,
                    left,
                    top,
                },
                px,
            ));
            x += w + 1;
            shelf = shelf.max(h);
        }
        atlas.height = (y + shelf + 1).max(1);
        atlas.pixels = vec![0u8; (atlas.width * atlas.height) as usize];
        for (k, slot, px) in placed {
            for row in 0..slot.h {
                let dst = ((slot.y + row) * atlas.width + slot.x) as usize;
                let src = (row * slot.w) as usize;
                atlas.pixels[dst..dst + slot.w as usize]
                    .copy_from_slice(&px[src..src + slot.w as usize]);
            }
            atlas.slots.insert(k, slot);
        }
        atlas
    }

    /// The quads of one text item, pen positions rounded to whole pixels.
    #[must_use]
    pub(crate) fn quads(
        &self,
        pos: [f32; 2],
        text: &str,
        size: f32,
        anchor: Anchor,
        rotated: bool,
    ) -> Vec<GlyphQuad> {
        let line = layout_line(text, size);
        let start = match anchor {
            Anchor::Left => 0.0,
            Anchor::Center => -0.5 * line.width,
            Anchor::Right => -line.width,
        };
        let (ox, oy) = (pos[0].round(), pos[1].round());
        line.glyphs
            .iter()
            .filter_map(|g| {
                let slot = *self.slots.get(&key(g.id, g.size_px))?;
                let lx = (start + g.x).round() + slot.left as f32;
                let ly = g.y.round() + slot.top as f32;
                let origin = if rotated {
                    // Local (lx, ly) -> device (ox + ly, oy - lx).
                    [ox + ly, oy - lx]
                } else {
                    [ox + lx, oy + ly]
                };
                Some(GlyphQuad {
                    origin,
                    rotated,
                    slot,
                })
            })
            .collect()
    }
}
