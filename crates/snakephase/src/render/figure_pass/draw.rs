//! Draw data of a scene: one vertex quad per primitive (six vertices),
//! grouped into batches that share an image texture and a scissor
//! rectangle. Pure CPU work; one builder per display item.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use super::super::glyph_atlas::GlyphAtlas;
use super::heat::{self, HeatImage, Placement};
use crate::figure::layout::{dashes, Cap, Item, Rect, Scene};
use crate::figure::{Anchor, Colormap, Rgba, ScalarGrid};

/// Primitive kinds, the `KIND_*` constants of `shaders/figure_pass.wgsl`.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// An axis-aligned box, covered by area.
    Rect = 0,
    /// A line segment, covered by distance.
    Segment = 1,
    /// A disc, covered by distance.
    Disc = 2,
    /// A triangle, covered by edge distance.
    Triangle = 3,
    /// A glyph from the coverage atlas.
    Glyph = 4,
    /// A heat map: its image, resampled to device pixels ([`heat`]).
    Heatmap = 5,
    /// A colorbar: the colormap along uv.y.
    Colorbar = 6,
}

/// The two per-primitive parameter vectors `a`, `b` of `VertexIn`, named
/// per kind as the shader reads them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Params {
    a: [f32; 4],
    b: [f32; 4],
}

impl Params {
    /// Rect: a = (x0, y0, x1, y1).
    fn rect(r: Rect) -> Self {
        Self {
            a: [r.x0, r.y0, r.x1, r.y1],
            b: [0.0; 4],
        }
    }
    /// Segment: a = (p.x, p.y, q.x, q.y), b = (half width, butt cap 0/1, _, _).
    fn segment(p: [f32; 2], q: [f32; 2], half_width: f32, butt: bool) -> Self {
        Self {
            a: [p[0], p[1], q[0], q[1]],
            b: [half_width, if butt { 1.0 } else { 0.0 }, 0.0, 0.0],
        }
    }
    /// Disc: a = (centre x, centre y, radius, _).
    fn disc(center: [f32; 2], radius: f32) -> Self {
        Self {
            a: [center[0], center[1], radius, 0.0],
            b: [0.0; 4],
        }
    }
    /// Triangle: a = (p0.x, p0.y, p1.x, p1.y), b = (p2.x, p2.y, _, _).
    fn triangle(p: [[f32; 2]; 3]) -> Self {
        Self {
            a: [p[0][0], p[0][1], p[1][0], p[1][1]],
            b: [p[2][0], p[2][1], 0.0, 0.0],
        }
    }
    /// Heat map: a = (left column, top row, _, _) of its image, device px.
    fn heatmap(img: &HeatImage) -> Self {
        Self {
            a: [img.x0 as f32, img.y0 as f32, 0.0, 0.0],
            b: [0.0; 4],
        }
    }
    /// Colorbar: a = (_, _, LUT row, _).
    fn colorbar(lut_row: f32) -> Self {
        Self {
            a: [0.0, 0.0, lut_row, 0.0],
            b: [0.0; 4],
        }
    }
    /// Glyphs take no parameters (uv addresses the atlas).
    const NONE: Self = Self {
        a: [0.0; 4],
        b: [0.0; 4],
    };
}

/// Mirrors `VertexIn` in the shader.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct Vertex {
    pos: [f32; 2],
    uv: [f32; 2],
    kind: u32,
    color: [u8; 4],
    a: [f32; 4],
    b: [f32; 4],
}

/// A run of vertices drawn with one image bind group and one scissor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Batch {
    /// Image bind group: 0 for none, k + 1 for `DrawData::images[k]`.
    pub(super) field: usize,
    /// Scissor rectangle, device px; `None`: the whole target.
    pub(super) clip: Option<Rect>,
    /// First vertex.
    pub(super) first: u32,
    /// Vertex count.
    pub(super) count: u32,
}

/// Vertices and batches of a scene, plus the heat-map images and colormaps
/// they refer to (the colormaps are the rows of the LUT texture).
pub(super) struct DrawData {
    pub(super) vertices: Vec<Vertex>,
    pub(super) batches: Vec<Batch>,
    pub(super) images: Vec<HeatImage>,
    pub(super) colormaps: Vec<Colormap>,
}

/// Corners of a rectangle, clockwise from the top left.
fn corners(r: Rect) -> [[f32; 2]; 4] {
    [[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]]
}

/// The bounding box of `r` grown by `grow` px on every side.
fn grown(r: Rect, grow: f32) -> Rect {
    Rect {
        x0: r.x0 - grow,
        y0: r.y0 - grow,
        x1: r.x1 + grow,
        y1: r.y1 + grow,
    }
}

struct Builder<'a> {
    data: DrawData,
    field: usize,
    atlas: &'a GlyphAtlas,
    /// The target, device px.
    size: (u32, u32),
}

impl Builder<'_> {
    fn start(&mut self, field: usize, clip: Option<Rect>) {
        let first = self.data.vertices.len() as u32;
        match self.data.batches.last_mut() {
            Some(b) if b.field == field && b.clip == clip => {}
            _ => self.data.batches.push(Batch {
                field,
                clip,
                first,
                count: 0,
            }),
        }
        self.field = field;
    }

    fn finish(&mut self) {
        let n = self.data.vertices.len() as u32;
        if let Some(b) = self.data.batches.last_mut() {
            b.count = n - b.first;
        }
    }

    /// A quad from four corners (in order around) and their uvs.
    fn quad(&mut self, c: [[f32; 2]; 4], uv: [[f32; 2]; 4], kind: Kind, color: Rgba, p: Params) {
        for i in [0usize, 1, 2, 0, 2, 3] {
            self.data.vertices.push(Vertex {
                pos: c[i],
                uv: uv[i],
                kind: kind as u32,
                color: color.0,
                a: p.a,
                b: p.b,
            });
        }
    }

    /// A quad over `r` grown by one pixel for the anti-aliased edge.
    fn box_quad(&mut self, r: Rect, kind: Kind, color: Rgba, p: Params) {
        self.quad(corners(grown(r, 1.0)), [[0.0; 2]; 4], kind, color, p);
    }

    /// The LUT row of a colormap, adding it on first use.
    fn lut_row(&mut self, c: Colormap) -> f32 {
        let maps = &mut self.data.colormaps;
        if let Some(i) = maps.iter().position(|x| *x == c) {
            i as f32
        } else {
            maps.push(c);
            (maps.len() - 1) as f32
        }
    }

    fn item(&mut self, item: &Item) {
        match item {
            Item::Heatmap {
                rect,
                grid,
                colormap,
                range,
                u,
                v,
            } => self.heatmap(*rect, grid, *colormap, *range, *u, *v),
            Item::Colorbar { rect, colormap } => self.colorbar(*rect, *colormap),
            Item::Line {
                points,
                width,
                color,
                dash,
                cap,
                clip,
            } => self.line(points, *width, *color, *dash, *cap, *clip),
            Item::Disc {
                center,
                radius,
                color,
                clip,
            } => self.disc(*center, *radius, *color, *clip),
            Item::Triangle { pts, color, clip } => self.triangle(*pts, *color, *clip),
            Item::Rect { rect, color, clip } => {
                self.start(self.field, *clip);
                self.box_quad(*rect, Kind::Rect, *color, Params::rect(*rect));
            }
            Item::Text {
                pos,
                text,
                size,
                color,
                anchor,
                rotated,
            } => self.text(*pos, text, *size, *color, *anchor, *rotated),
        }
        self.finish();
    }

    fn heatmap(
        &mut self,
        rect: Rect,
        grid: &Arc<ScalarGrid>,
        colormap: Colormap,
        range: (f32, f32),
        u: (f32, f32),
        v: (f32, f32),
    ) {
        let at = Placement { rect, u, v };
        let Some(img) = heat::resample(grid, colormap, range, at, self.size) else {
            return;
        };
        // A quad over exactly the image's pixels.
        let (x0, y0) = (img.x0 as f32, img.y0 as f32);
        let r = Rect {
            x0,
            y0,
            x1: x0 + img.width as f32,
            y1: y0 + img.height as f32,
        };
        let p = Params::heatmap(&img);
        self.data.images.push(img);
        self.start(self.data.images.len(), None);
        self.quad(corners(r), [[0.0; 2]; 4], Kind::Heatmap, Rgba::WHITE, p);
    }

    fn colorbar(&mut self, rect: Rect, colormap: Colormap) {
        self.start(self.field, None);
        let row = self.lut_row(colormap);
        let uv = [[0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]];
        let p = Params::colorbar(row);
        self.quad(corners(rect), uv, Kind::Colorbar, Rgba::WHITE, p);
    }

    fn line(
        &mut self,
        points: &[[f32; 2]],
        width: f32,
        color: Rgba,
        dash: Option<(f32, f32)>,
        cap: Cap,
        clip: Option<Rect>,
    ) {
        self.start(self.field, clip);
        let parts = match dash {
            Some((on, off)) => dashes(points, on, off),
            None => vec![points.to_vec()],
        };
        for part in parts {
            for w in part.windows(2) {
                self.segment(w[0], w[1], width, color, cap);
            }
        }
    }

    /// A segment's quad: its rectangle grown by one pixel across, and along
    /// by the half width plus one for round caps (by one for butt caps).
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
        let params = Params::segment(p, q, hw, cap == Cap::Butt);
        self.quad(c, [[0.0; 2]; 4], Kind::Segment, color, params);
    }

    fn disc(&mut self, center: [f32; 2], radius: f32, color: Rgba, clip: Option<Rect>) {
        self.start(self.field, clip);
        let r = Rect {
            x0: center[0] - radius,
            y0: center[1] - radius,
            x1: center[0] + radius,
            y1: center[1] + radius,
        };
        self.box_quad(r, Kind::Disc, color, Params::disc(center, radius));
    }

    fn triangle(&mut self, pts: [[f32; 2]; 3], color: Rgba, clip: Option<Rect>) {
        self.start(self.field, clip);
        let r = Rect {
            x0: pts.iter().map(|p| p[0]).fold(f32::INFINITY, f32::min),
            y0: pts.iter().map(|p| p[1]).fold(f32::INFINITY, f32::min),
            x1: pts.iter().map(|p| p[0]).fold(f32::NEG_INFINITY, f32::max),
            y1: pts.iter().map(|p| p[1]).fold(f32::NEG_INFINITY, f32::max),
        };
        self.box_quad(r, Kind::Triangle, color, Params::triangle(pts));
    }

    fn text(
        &mut self,
        pos: [f32; 2],
        text: &str,
        size: f32,
        color: Rgba,
        anchor: Anchor,
        rotated: bool,
    ) {
        self.start(self.field, None);
        for q in self.atlas.quads(pos, text, size, anchor, rotated) {
            let (w, h) = (q.slot.w as f32, q.slot.h as f32);
            let (sx, sy) = (q.slot.x as f32, q.slot.y as f32);
            let o = q.origin;
            let uv = [[sx, sy], [sx + w, sy], [sx + w, sy + h], [sx, sy + h]];
            let c = if q.rotated {
                // Texel (u, v) sits at device (o.x + v, o.y − u).
                [
                    [o[0], o[1]],
                    [o[0], o[1] - w],
                    [o[0] + h, o[1] - w],
                    [o[0] + h, o[1]],
                ]
            } else {
                [
                    [o[0], o[1]],
                    [o[0] + w, o[1]],
                    [o[0] + w, o[1] + h],
                    [o[0], o[1] + h],
                ]
            };
            self.quad(c, uv, Kind::Glyph, color, Params::NONE);
        }
    }
}

impl DrawData {
    /// The draw data of `scene`, with glyphs from `atlas` and each heat
    /// map resampled to the scene's pixels.
    pub(super) fn build(scene: &Scene, atlas: &GlyphAtlas) -> Self {
        let mut bld = Builder {
            data: Self {
                vertices: Vec::new(),
                batches: Vec::new(),
                images: Vec::new(),
                colormaps: Vec::new(),
            },
            field: 0,
            atlas,
            size: (scene.width, scene.height),
        };
        for item in &scene.items {
            bld.item(item);
        }
        let mut data = bld.data;
        data.batches.retain(|b| b.count > 0);
        if data.colormaps.is_empty() {
            data.colormaps.push(Colormap::RED_BLUE);
        }
        data
    }
}
