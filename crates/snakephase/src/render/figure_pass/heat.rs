//! Heat maps resampled to device pixels on the CPU: the grid is usually
//! far denser than the pixels that show it (a 1024² field in a 400 px
//! panel), and a software rasteriser samples a texture slowly, so each
//! covered pixel is coloured here once and the pass draws the result as an
//! image. Per pixel: a 2×2 supersample over the pixel's footprint in the
//! grid, each sample bilinear where its four nodes are valid, else the
//! nearest node, else masked ([`Rgba::MASKED`]); valid samples are
//! coloured through the colormap's 256-entry RGBA8 table, interpolated
//! between entries (tabulated once at [`FINE`] points, so a sample's colour
//! is one lookup: within a quarter of a byte of the exact interpolation).
//! Bilinear is separable: each image row first blends its two grid rows
//! per sample row (one pass over a grid row, which vectorises), then each
//! sample interpolates along that blended row.

use rayon::prelude::*;

use crate::figure::layout::Rect;
use crate::figure::{Colormap, Rgba, ScalarGrid};

/// A heat map's pixels: `width × height` RGBA8, rows top to bottom, whose
/// top-left pixel is device pixel (`x0`, `y0`).
pub(super) struct HeatImage {
    /// Left column, device px.
    pub(super) x0: u32,
    /// Top row, device px.
    pub(super) y0: u32,
    /// Columns.
    pub(super) width: u32,
    /// Rows.
    pub(super) height: u32,
    /// `width × height × 4` bytes.
    pub(super) rgba: Vec<u8>,
}

/// The map from a heat-map rectangle's device pixels to fractional node
/// indices of its grid: column index `u.0` at the left edge and `u.1` at
/// the right, row index `v.0` at the top and `v.1` at the bottom (row 0 at
/// the bottom of the data), as `Item::Heatmap` gives them.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placement {
    /// Where, device px.
    pub(super) rect: Rect,
    /// Column index at the left and right edges.
    pub(super) u: (f32, f32),
    /// Row index at the top and bottom edges.
    pub(super) v: (f32, f32),
}

/// The pixels of a heat map of `grid` placed by `at` on a `size` target,
/// values `range.0` ↦ t = 0 and `range.1` ↦ t = 1 of `colormap`: every
/// pixel whose centre lies in the rectangle (left and top edges inclusive)
/// and on the target. `None` when no pixel centre does.
pub(super) fn resample(
    grid: &ScalarGrid,
    colormap: Colormap,
    range: (f32, f32),
    at: Placement,
    size: (u32, u32),
) -> Option<HeatImage> {
    let r = at.rect;
    // Pixel c covers centre c + 0.5: the first centre at or after the
    // left edge, the last before the right edge.
    let first = |lo: f32| (lo - 0.5).ceil().max(0.0);
    let end = |hi: f32, n: u32| (hi - 0.5).ceil().clamp(0.0, n as f32);
    let (x0, x1) = (first(r.x0.min(r.x1)), end(r.x0.max(r.x1), size.0));
    let (y0, y1) = (first(r.y0.min(r.y1)), end(r.y0.max(r.y1), size.1));
    if x1 <= x0 || y1 <= y0 || grid.nx == 0 || grid.ny == 0 {
        return None;
    }
    let (x0, y0) = (x0 as u32, y0 as u32);
    let (width, height) = (x1 as u32 - x0, y1 as u32 - y0);
    let lut = fine_table(colormap);
    let sampler = Sampler::new(grid, &lut, range, at, (x0, width), (y0, height));
    let mut rgba = vec![0u8; width as usize * height as usize * 4];
    rgba.par_chunks_mut(width as usize * 4)
        .enumerate()
        .for_each_init(
            || BlendedRows::new(grid.nx),
            |rows, (row, out)| sampler.row(row, out, rows),
        );
    Some(HeatImage {
        x0,
        y0,
        width,
        height,
        rgba,
    })
}

/// Where one sample falls along one axis of the grid: the two nodes
/// around it, the fraction between them, and the nearest node.
#[derive(Clone, Copy, Debug)]
struct Tap {
    lo: usize,
    hi: usize,
    frac: f32,
    nearest: usize,
}

impl Tap {
    /// The tap at fractional node index `q` on an axis of `n` nodes
    /// (clamped to the axis).
    fn at(q: f32, n: usize) -> Self {
        let q = q.clamp(0.0, n.saturating_sub(1) as f32);
        let lo = (q.floor() as usize).min(n.saturating_sub(2));
        Self {
            lo,
            hi: (lo + 1).min(n - 1),
            frac: q - lo as f32,
            nearest: ((q + 0.5).floor() as usize).min(n - 1),
        }
    }
}

/// The fractional node index at pixel centre `c` of an edge-to-edge map
/// from device `(p0, p1)` to node `(q0, q1)`, shifted by `offset` nodes.
fn node_at(c: f32, (p0, p1): (f32, f32), (q0, q1): (f32, f32), offset: f32) -> f32 {
    q0 + (c - p0) / (p1 - p0) * (q1 - q0) + offset
}

/// `x` rounded to the nearest integer (ties to even) for 0 ≤ x < 2²²:
/// adding 1.5·2²³ leaves round(x) in the low mantissa bits, cheaper than
/// the saturating float-to-integer cast. Other inputs (NaN) give some
/// value below 2²², which callers clamp.
fn round_small(x: f32) -> usize {
    ((x + 12_582_912.0).to_bits() & 0x3f_ffff) as usize
}

/// Entries of the finely tabulated colormap.
const FINE: usize = 4096;

/// The colormap's 256-entry table, linear between entries, at `FINE`
/// evenly spaced t in [0, 1], RGB as fractions of 255.
fn fine_table(colormap: Colormap) -> Vec<[f32; 3]> {
    let lut: Vec<[f32; 3]> = colormap
        .lut()
        .into_iter()
        .map(|c| [0, 1, 2].map(|k| f32::from(c[k]) / 255.0))
        .collect();
    let last = (lut.len() - 1) as f32;
    (0..FINE)
        .map(|j| {
            let x = j as f32 / (FINE - 1) as f32 * last;
            // x ≥ 0: truncation is the floor.
            let i = (x as usize).min(lut.len().saturating_sub(2));
            let f = x - i as f32;
            let (a, b) = (lut[i], lut[(i + 1).min(lut.len() - 1)]);
            [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * f)
        })
        .collect()
}

/// The two sample rows of one image row, each blended between its two
/// grid rows: values and whether both nodes are valid, per grid column.
struct BlendedRows {
    values: [Vec<f32>; 2],
    valid: [Vec<bool>; 2],
}

impl BlendedRows {
    fn new(nx: usize) -> Self {
        Self {
            values: [vec![0.0; nx], vec![0.0; nx]],
            valid: [vec![false; nx], vec![false; nx]],
        }
    }
}

/// One heat map's colouring state: the two sample taps of every image
/// column and row (the 2×2 supersample at ±¼ of the pixel's footprint).
struct Sampler<'a> {
    grid: &'a ScalarGrid,
    /// The colour table at `FINE` points, RGB in [0, 1].
    lut: &'a [[f32; 3]],
    /// Value at t = 0 and (`FINE` − 1) / (value at t = 1 − value at t = 0).
    lo: f32,
    to_entry: f32,
    cols: Vec<[Tap; 2]>,
    rows: Vec<[Tap; 2]>,
    masked: [f32; 3],
}

impl<'a> Sampler<'a> {
    fn new(
        grid: &'a ScalarGrid,
        lut: &'a [[f32; 3]],
        range: (f32, f32),
        at: Placement,
        (x0, width): (u32, u32),
        (y0, height): (u32, u32),
    ) -> Self {
        let r = at.rect;
        let du = (at.u.1 - at.u.0) / r.w().max(1e-3);
        let dv = (at.v.0 - at.v.1) / r.h().max(1e-3);
        let (ox, oy) = (0.25 * du.abs(), 0.25 * dv.abs());
        let taps = |start: u32, count: u32, edges: (f32, f32), nodes: (f32, f32), o: f32, n| {
            (start..start + count)
                .map(|c| {
                    let q = node_at(c as f32 + 0.5, edges, nodes, 0.0);
                    [Tap::at(q - o, n), Tap::at(q + o, n)]
                })
                .collect()
        };
        let m = Rgba::MASKED.0;
        Self {
            grid,
            lut,
            lo: range.0,
            to_entry: (lut.len() - 1) as f32 / (range.1 - range.0),
            cols: taps(x0, width, (r.x0, r.x1), at.u, ox, grid.nx),
            rows: taps(y0, height, (r.y0, r.y1), at.v, oy, grid.ny),
            masked: [
                f32::from(m[0]) / 255.0,
                f32::from(m[1]) / 255.0,
                f32::from(m[2]) / 255.0,
            ],
        }
    }

    /// Image row `row` into `out` (RGBA8 per pixel), `rows` as scratch.
    fn row(&self, row: usize, out: &mut [u8], rows: &mut BlendedRows) {
        let taps = self.rows[row];
        for (k, y) in taps.into_iter().enumerate() {
            self.blend(y, &mut rows.values[k], &mut rows.valid[k]);
        }
        for (px, &cols) in out.chunks_exact_mut(4).zip(&self.cols) {
            let mut acc = [0f32; 3];
            for (k, &y) in taps.iter().enumerate() {
                for &x in &cols {
                    let c = match self.sample(&rows.values[k], &rows.valid[k], x, y) {
                        Some(s) => self.colour(s),
                        None => self.masked,
                    };
                    for (a, c) in acc.iter_mut().zip(c) {
                        *a += c;
                    }
                }
            }
            // The mean of the four samples, 0..=255 (acc ≥ 0).
            let byte = |x: f32| round_small(x * (0.25 * 255.0)).min(255) as u8;
            px.copy_from_slice(&[byte(acc[0]), byte(acc[1]), byte(acc[2]), 255]);
        }
    }

    /// Grid rows `y.lo` and `y.hi` blended at `y.frac` into `values`, with
    /// whether both nodes of each column are valid.
    fn blend(&self, y: Tap, values: &mut [f32], valid: &mut [bool]) {
        let g = self.grid;
        let nx = g.nx;
        let (v0, v1) = (&g.values[y.lo * nx..][..nx], &g.values[y.hi * nx..][..nx]);
        let (k0, k1) = (&g.valid[y.lo * nx..][..nx], &g.valid[y.hi * nx..][..nx]);
        for ((v, a), b) in values.iter_mut().zip(v0).zip(v1) {
            *v = a + (b - a) * y.frac;
        }
        for ((out, a), b) in valid.iter_mut().zip(k0).zip(k1) {
            *out = *a & *b;
        }
    }

    /// The field at taps (`x`, `y`) from the blended row (`values`,
    /// `valid`) of `y`: bilinear where the four neighbouring nodes are
    /// valid, else the nearest node's value, `None` where that is masked.
    fn sample(&self, values: &[f32], valid: &[bool], x: Tap, y: Tap) -> Option<f32> {
        if valid[x.lo] & valid[x.hi] {
            let (a, b) = (values[x.lo], values[x.hi]);
            return Some(a + (b - a) * x.frac);
        }
        let g = self.grid;
        let n = y.nearest * g.nx + x.nearest;
        g.valid[n].then(|| g.values[n])
    }

    /// The colormap at the value `s` (clamped to the range): the nearest
    /// entry of the fine table.
    fn colour(&self, s: f32) -> [f32; 3] {
        let last = (self.lut.len() - 1) as f32;
        let x = ((s - self.lo) * self.to_entry).clamp(0.0, last);
        self.lut[round_small(x).min(self.lut.len() - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(rect: Rect, n: usize) -> Placement {
        Placement {
            rect,
            u: (0.0, (n - 1) as f32),
            v: ((n - 1) as f32, 0.0),
        }
    }

    #[test]
    fn small_rounding_is_round_to_nearest() {
        for (x, want) in [
            (0.0, 0),
            (0.49, 0),
            (0.51, 1),
            (1.5, 2),
            (2.5, 2),
            (254.6, 255),
        ] {
            assert_eq!(round_small(x), want, "{x}");
        }
        assert_eq!(round_small(4095.0), 4095);
        assert!(round_small(f32::NAN) < 1 << 22);
    }

    #[test]
    fn covers_the_pixels_whose_centres_lie_inside() {
        let g = ScalarGrid::from_fn((0.0, 1.0), (0.0, 1.0), 8, 8, |x, _| x);
        let rect = Rect {
            x0: 10.4,
            y0: 3.6,
            x1: 20.5,
            y1: 9.5,
        };
        let img =
            resample(&g, Colormap::VIRIDIS, (0.0, 1.0), at(rect, 8), (100, 100)).expect("pixels");
        // Centres 10.5 ..= 19.5 and 4.5 ..= 8.5.
        assert_eq!((img.x0, img.y0, img.width, img.height), (10, 4, 10, 5));
        assert_eq!(img.rgba.len(), 10 * 5 * 4);
        // Off the target: clipped; outside entirely: none.
        let img =
            resample(&g, Colormap::VIRIDIS, (0.0, 1.0), at(rect, 8), (15, 6)).expect("pixels");
        assert_eq!((img.width, img.height), (5, 2));
        assert!(resample(&g, Colormap::VIRIDIS, (0.0, 1.0), at(rect, 8), (5, 5)).is_none());
    }

    #[test]
    fn colours_follow_the_table_and_the_mask() {
        // Constant field at the top of the range: the table's last entry.
        let g = ScalarGrid::from_fn((0.0, 1.0), (0.0, 1.0), 4, 4, |_, _| 1.0);
        let rect = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 4.0,
            y1: 4.0,
        };
        let img = resample(&g, Colormap::VIRIDIS, (0.0, 1.0), at(rect, 4), (4, 4)).expect("px");
        let top = Colormap::VIRIDIS.lut()[255];
        assert_eq!(&img.rgba[..4], &[top[0], top[1], top[2], 255]);
        // All masked: the masked colour.
        let masked = ScalarGrid::new((0.0, 1.0), (0.0, 1.0), 4, 4, vec![0.0; 16], vec![false; 16]);
        let img =
            resample(&masked, Colormap::VIRIDIS, (0.0, 1.0), at(rect, 4), (4, 4)).expect("px");
        let m = Rgba::MASKED.0;
        assert_eq!(&img.rgba[..4], &[m[0], m[1], m[2], 255]);
    }
}
