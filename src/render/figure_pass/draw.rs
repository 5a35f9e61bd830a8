//! Draw data of a scene: one vertex quad per primitive (six vertices),
//! grouped into batches that share a primitive kind, a field texture and a
//! scissor rectangle. Pure CPU work; one builder per display item.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use super::super::glyph_atlas::GlyphAtlas;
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
    /// A heat map sampled from the field texture.
    Heatmap = 5,
    /// A colorbar: the colormap along uv.y.
    Colorbar = 6,
}

impl Kind {
    /// Number of kinds.
    pub(super) const COUNT: usize = 7;

    /// The fragment entry point of this kind's pipeline.
    pub(super) fn entry_point(self) -> &'static str {
        match self {
            Self::Rect => "fs_rect",
            Self::Segment => "fs_segment",
            Self::Disc => "fs_disc",
            Self::Triangle => "fs_triangle",
            Self::Glyph => "fs_glyph",
            Self::Heatmap => "fs_heatmap",
            Self::Colorbar => "fs_colorbar",
        }
    }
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
    /// Heat map: a = (value at t = 0, value at t = 1, LUT row, _),
    /// b = (|du/dx|, |dv/dy|, _, _), the pixel footprint in nodes.
    fn heatmap(range: (f32, f32), lut_row: f32, du: f32, dv: f32) -> Self {
        Self {
            a: [range.0, range.1, lut_row, 0.0],
            b: [du, dv, 0.0, 0.0],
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

/// A run of vertices of one primitive kind drawn with one field bind
/// group and one scissor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Batch {
    /// The primitive kind (its pipeline).
    pub(super) kind: Kind,
    /// Field bind group: 0 for none, k + 1 for `DrawData::fields[k]`.
    pub(super) field: usize,
    /// Scissor rectangle, device px; `None`: the whole target.
    pub(super) clip: Option<Rect>,
    /// First vertex.
    pub(super) first: u32,
    /// Vertex count.
    pub(super) count: u32,
}

/// Vertices and batches of a scene, plus the heat-map grids and colormaps
/// they refer to (the colormaps are the rows of the LUT texture).
pub(super) struct DrawData {
    pub(super) vertices: Vec<Vertex>,
    pub(super) batches: Vec<Batch>,
    pub(super) fields: Vec<Arc<ScalarGrid>>,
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
    max_texture: u32,
}

impl Builder<'_> {
    fn start(&mut self, kind: Kind, field: usize, clip: Option<Rect>) {
        let first = self.data.vertices.len() as u32;
        match self.data.batches.last_mut() {
            Some(b) if b.kind == kind && b.field == field && b.clip == clip => {}
            _ => self.data.batches.push(Batch {
                kind,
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

    /// The field bind group of a grid, adding the grid on first use.
    fn field_index(&mut self, grid: &Arc<ScalarGrid>) -> usize {
        let fields = &mut self.data.fields;
        let idx = fields
            .iter()
            .position(|g| Arc::ptr_eq(g, grid))
            .unwrap_or_else(|| {
                fields.push(grid.clone());
                fields.len() - 1
            });
        idx + 1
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
                self.start(Kind::Rect, self.field, *clip);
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
        let field = self.field_index(grid);
        self.start(Kind::Heatmap, field, None);
        let row = self.lut_row(colormap);
        // Texture rows run upward in the data; v.0 is the top edge.
        // Node indices of a decimated texture (see `upload::field_texels`).
        let max = self.max_texture as usize;
        let sx = grid.nx.div_ceil(max).max(1) as f32;
        let sy = grid.ny.div_ceil(max).max(1) as f32;
        let (u, v) = ((u.0 / sx, u.1 / sx), (v.0 / sy, v.1 / sy));
        let du = (u.1 - u.0) / rect.w().max(1e-3);
        let dv = (v.0 - v.1) / rect.h().max(1e-3);
        let uv = [[u.0, v.0], [u.1, v.0], [u.1, v.1], [u.0, v.1]];
        let p = Params::heatmap(range, row, du.abs(), dv.abs());
        self.quad(corners(rect), uv, Kind::Heatmap, Rgba::WHITE, p);
    }

    fn colorbar(&mut self, rect: Rect, colormap: Colormap) {
        self.start(Kind::Colorbar, self.field, None);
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
        self.start(Kind::Segment, self.field, clip);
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
        self.start(Kind::Disc, self.field, clip);
        let r = Rect {
            x0: center[0] - radius,
            y0: center[1] - radius,
            x1: center[0] + radius,
            y1: center[1] + radius,
        };
        self.box_quad(r, Kind::Disc, color, Params::disc(center, radius));
    }

    fn triangle(&mut self, pts: [[f32; 2]; 3], color: Rgba, clip: Option<Rect>) {
        self.start(Kind::Triangle, self.field, clip);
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
        self.start(Kind::Glyph, self.field, None);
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
    /// The draw data of `scene`, with glyphs from `atlas` and heat-map
    /// node indices for textures of at most `max_texture` px per side.
    pub(super) fn build(scene: &Scene, atlas: &GlyphAtlas, max_texture: u32) -> Self {
        let mut bld = Builder {
            data: Self {
                vertices: Vec::new(),
                batches: Vec::new(),
                fields: Vec::new(),
                colormaps: Vec::new(),
            },
            field: 0,
            atlas,
            max_texture,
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
