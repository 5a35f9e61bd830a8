//! Marching squares: iso-lines of a [`ScalarGrid`] as polylines in data
//! coordinates. Cells with a masked corner are skipped (the line stops at
//! the mask); saddle cells are resolved by the cell-centre average.
//! Segments are joined into polylines through shared cell-edge crossings.
//! All levels are extracted in one pass over the grid, rows in parallel.

use rayon::prelude::*;

use super::ScalarGrid;

/// Crossing id of a cell edge: 2·(iy·nx + ix) for the horizontal edge from
/// (ix, iy) to (ix+1, iy), +1 for the vertical edge from (ix, iy) to (ix, iy+1).
type EdgeId = usize;

/// A segment between two edge crossings of one cell.
type Segment = (EdgeId, EdgeId);

/// Grid rows per parallel task of the cell pass.
const ROWS_PER_TASK: usize = 16;

/// Iso-lines of `grid` at `level`, each an open or closed polyline (a closed
/// one repeats its first point at the end).
#[must_use]
pub fn contour(grid: &ScalarGrid, level: f64) -> Vec<Vec<[f64; 2]>> {
    contour_levels(grid, &[level]).pop().unwrap_or_default()
}

/// Iso-lines of `grid` at every one of `levels`, in the order given: entry k
/// holds the polylines of `levels[k]`, the same as [`contour`] at that level.
#[must_use]
pub fn contour_levels(grid: &ScalarGrid, levels: &[f64]) -> Vec<Vec<Vec<[f64; 2]>>> {
    let (nx, ny) = (grid.nx, grid.ny);
    if nx < 2 || ny < 2 || levels.is_empty() {
        return vec![Vec::new(); levels.len()];
    }
    if levels.len() > MAX_BANDS {
        // Each level's lines are independent of the others.
        return levels
            .chunks(MAX_BANDS)
            .flat_map(|part| contour_levels(grid, part))
            .collect();
    }
    let lv: Vec<f32> = levels.iter().map(|&l| l as f32).collect();
    // Level indices in ascending f32 order, for the range search.
    // A NaN level crosses no cell (every `corner >= NaN` is false).
    let mut order: Vec<usize> = (0..lv.len()).filter(|&k| !lv[k].is_nan()).collect();
    order.sort_by(|&i, &j| lv[i].total_cmp(&lv[j]));
    let sorted: Vec<f32> = order.iter().map(|&k| lv[k]).collect();
    let tasks: Vec<Vec<Vec<Segment>>> = (0..ny - 1)
        .step_by(ROWS_PER_TASK)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|iy0| {
            let iy1 = (iy0 + ROWS_PER_TASK).min(ny - 1);
            // The bands of node rows iy0..=iy1, each row's computed here
            // (the task's last row again by the next task).
            let mut bands = vec![0u16; (iy1 - iy0 + 1) * nx];
            for (k, out) in bands.chunks_exact_mut(nx).enumerate() {
                let r = (iy0 + k) * nx;
                row_bands(
                    &grid.values[r..r + nx],
                    &grid.valid[r..r + nx],
                    &sorted,
                    out,
                );
            }
            let mut segs = vec![Vec::new(); lv.len()];
            for (k, pair) in bands.windows(2 * nx).step_by(nx).enumerate() {
                let (lower, upper) = pair.split_at(nx);
                let rows = RowBands { lower, upper };
                row_segments(grid, &rows, iy0 + k, &lv, &order, &mut segs);
            }
            segs
        })
        .collect();
    // Concatenate per level in row order: the segment order of a per-level pass.
    let mut per_level: Vec<Vec<Segment>> = vec![Vec::new(); lv.len()];
    for task in tasks {
        for (all, part) in per_level.iter_mut().zip(task) {
            all.extend(part);
        }
    }
    per_level
        .par_iter()
        .zip(levels.par_iter())
        .map(|(segs, &level)| {
            join(segs)
                .into_iter()
                .map(|ids| ids.into_iter().map(|e| crossing(grid, level, e)).collect())
                .collect()
        })
        .collect()
}

/// Point in data coordinates where edge `e` crosses `level`.
fn crossing(grid: &ScalarGrid, level: f64, e: EdgeId) -> [f64; 2] {
    let nx = grid.nx;
    let hx = (grid.x.1 - grid.x.0) / (nx - 1) as f64;
    let hy = (grid.y.1 - grid.y.0) / (grid.ny - 1) as f64;
    let v = |ix: usize, iy: usize| grid.values[iy * nx + ix];
    let p = e / 2;
    let (ix, iy) = (p % nx, p / nx);
    let a = f64::from(v(ix, iy));
    let (jx, jy) = if e.is_multiple_of(2) {
        (ix + 1, iy)
    } else {
        (ix, iy + 1)
    };
    let b = f64::from(v(jx, jy));
    let t = if (b - a).abs() > 0.0 {
        ((level - a) / (b - a)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let x = grid.x.0 + (ix as f64 + t * (jx - ix) as f64) * hx;
    let y = grid.y.0 + (iy as f64 + t * (jy - iy) as f64) * hy;
    [x, y]
}

/// Most levels of one banded pass (a band index is a `u16` below the two
/// markers).
const MAX_BANDS: usize = (u16::MAX - 2) as usize;

/// Band of a masked node.
const BAND_MASKED: u16 = u16::MAX;

/// Band of a valid NaN node (every level is tried on its cells).
const BAND_NAN: u16 = u16::MAX - 1;

/// The band of every node of one grid row (`values`, `valid`) into `out`:
/// how many of the `sorted` levels lie at or below its value
/// ([`BAND_MASKED`], [`BAND_NAN`] for those). The band of a cell's smallest
/// corner is the smallest of its corners' bands, and so for the largest:
/// the levels crossing a cell (min < level <= max) are the sorted levels
/// from the smallest corner band up to the largest.
fn row_bands(values: &[f32], valid: &[bool], sorted: &[f32], out: &mut [u16]) {
    if sorted.len() <= 16 {
        // A few levels: one branch-free count per level over the row
        // (vectorises; NaN counts nothing and is marked below).
        out.fill(0);
        for &l in sorted {
            for (b, &v) in out.iter_mut().zip(values) {
                *b += u16::from(l <= v);
            }
        }
    } else {
        for (b, &v) in out.iter_mut().zip(values) {
            // At most MAX_BANDS levels: fits below the markers.
            *b = sorted.partition_point(|&l| l <= v) as u16;
        }
    }
    for ((b, &v), &ok) in out.iter_mut().zip(values).zip(valid) {
        *b = if !ok {
            BAND_MASKED
        } else if v.is_nan() {
            BAND_NAN
        } else {
            *b
        };
    }
}

/// The bands ([`row_bands`]) of the two node rows below and above one row
/// of cells.
struct RowBands<'a> {
    lower: &'a [u16],
    upper: &'a [u16],
}

/// Appends the segments of the cells of row `iy` (between grid rows iy and
/// iy + 1) to `segs[k]` for every level `lv[k]` that crosses them. `order`
/// lists the level indices by ascending value and `bands` holds the
/// bands of the two node rows ([`row_bands`]).
fn row_segments(
    grid: &ScalarGrid,
    bands: &RowBands,
    iy: usize,
    lv: &[f32],
    order: &[usize],
    segs: &mut [Vec<Segment>],
) {
    let nx = grid.nx;
    let vals = &grid.values[..];
    let (r0, r1) = (iy * nx, (iy + 1) * nx);
    let cells = bands
        .lower
        .windows(2)
        .zip(bands.upper.windows(2))
        .enumerate();
    for (ix, (l, u)) in cells {
        let (b00, b10, b01, b11) = (l[0], l[1], u[0], u[1]);
        // Most cells lie inside one band: no level crosses them.
        if (b00 ^ b10) | (b00 ^ b01) | (b00 ^ b11) == 0 && b00 != BAND_NAN {
            continue;
        }
        let (i00, i10, i01, i11) = (r0 + ix, r0 + ix + 1, r1 + ix, r1 + ix + 1);
        let hi = b00.max(b10).max(b01).max(b11);
        if hi == BAND_MASKED {
            continue;
        }
        // A level crosses the cell iff min < level <= max (case not 0 or 15);
        // with a NaN corner every level is tried.
        let (lo, hi) = if hi == BAND_NAN {
            (0, order.len())
        } else {
            (usize::from(b00.min(b10).min(b01).min(b11)), usize::from(hi))
        };
        if lo >= hi {
            continue;
        }
        let (a, b, c, d) = (vals[i00], vals[i10], vals[i11], vals[i01]);
        let corners = [a, b, c, d];
        let edges = CellEdges {
            bottom: 2 * (iy * nx + ix),
            top: 2 * ((iy + 1) * nx + ix),
            left: 2 * (iy * nx + ix) + 1,
            right: 2 * (iy * nx + ix + 1) + 1,
        };
        for &k in &order[lo..hi] {
            cell_segments(corners, lv[k], &edges, &mut segs[k]);
        }
    }
}

/// Edge crossing ids of one cell's four edges.
struct CellEdges {
    bottom: EdgeId,
    top: EdgeId,
    left: EdgeId,
    right: EdgeId,
}

/// Appends the marching-squares segments of a cell with corner values
/// `[a, b, c, d]` (counter-clockwise from (ix, iy)) at level `lv`.
fn cell_segments([a, b, c, d]: [f32; 4], lv: f32, e: &CellEdges, segs: &mut Vec<Segment>) {
    let case = usize::from(a >= lv)
        | usize::from(b >= lv) << 1
        | usize::from(c >= lv) << 2
        | usize::from(d >= lv) << 3;
    let CellEdges {
        bottom,
        top,
        left,
        right,
    } = *e;
    let centre_high = (a + b + c + d) * 0.25 >= lv;
    match case {
        1 | 14 => segs.push((left, bottom)),
        2 | 13 => segs.push((bottom, right)),
        3 | 12 => segs.push((left, right)),
        4 | 11 => segs.push((right, top)),
        6 | 9 => segs.push((bottom, top)),
        7 | 8 => segs.push((left, top)),
        5 => {
            // a and c high.
            if centre_high {
                segs.push((left, top));
                segs.push((bottom, right));
            } else {
                segs.push((left, bottom));
                segs.push((right, top));
            }
        }
        10 => {
            // b and d high.
            if centre_high {
                segs.push((left, bottom));
                segs.push((right, top));
            } else {
                segs.push((left, top));
                segs.push((bottom, right));
            }
        }
        _ => {}
    }
}

/// No neighbour: the end of a chain.
const NONE: u32 = u32::MAX;

/// Joins segments sharing an edge crossing into chains of crossings. A
/// crossing lies on one cell edge, which at most two cells share, and a
/// cell's segments touch distinct edges: so each crossing ends at most two
/// segments, and the neighbour across each end of a segment is found by
/// sorting the (crossing, segment) pairs once (no hashing).
fn join(segs: &[Segment]) -> Vec<Vec<EdgeId>> {
    // Segment ids fit u32: a grid has fewer than 2³² crossings in practice;
    // beyond that, fall back to the unsorted walk below with no links.
    let Ok(count) = u32::try_from(segs.len()) else {
        return segs.iter().map(|&(a, b)| vec![a, b]).collect();
    };
    let mut ends: Vec<(EdgeId, u32)> = Vec::with_capacity(2 * segs.len());
    for (k, &(a, b)) in (0..count).zip(segs) {
        ends.push((a, k));
        ends.push((b, k));
    }
    ends.sort_unstable();
    // next[2k] is the other segment at segs[k].0, next[2k + 1] at segs[k].1.
    let mut next = vec![NONE; 2 * segs.len()];
    let mut link = |k: u32, e: EdgeId, other: u32| {
        let s = segs[k as usize];
        let slot = 2 * k as usize + usize::from(s.0 != e);
        next[slot] = other;
    };
    for w in ends.chunk_by(|x, y| x.0 == y.0) {
        if let [(e, k), (_, j)] = *w {
            link(k, e, j);
            link(j, e, k);
        }
    }
    let other_end = |k: usize, e: EdgeId| if segs[k].0 == e { segs[k].1 } else { segs[k].0 };
    let neighbour = |k: usize, e: EdgeId| {
        let slot = 2 * k + usize::from(segs[k].0 != e);
        (next[slot] != NONE).then(|| next[slot] as usize)
    };
    let mut used = vec![false; segs.len()];
    // Walks from segment k out through its end e while the neighbour there
    // is unused, pushing each new far end.
    let walk = |mut k: usize, mut e: EdgeId, used: &mut [bool], out: &mut Vec<EdgeId>| {
        while let Some(j) = neighbour(k, e).filter(|&j| !used[j]) {
            used[j] = true;
            e = other_end(j, e);
            out.push(e);
            k = j;
        }
    };
    let mut out = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let (a, b) = segs[start];
        // Walk forward from b, then backward from a.
        let mut fwd = vec![a, b];
        walk(start, b, &mut used, &mut fwd);
        let mut back = Vec::new();
        walk(start, a, &mut used, &mut back);
        back.reverse();
        back.extend(fwd);
        out.push(back);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_contour_is_one_closed_loop_of_right_radius() {
        let g = ScalarGrid::from_fn((-1.0, 1.0), (-1.0, 1.0), 81, 81, |x, y| x * x + y * y);
        let lines = contour(&g, 0.25);
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert_eq!(l.first(), l.last(), "closed");
        // Linear interpolation of r² between nodes 0.025 apart: error in r
        // below h²/(8r)·… ≈ 1e-3; allow 2e-3.
        for p in l {
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!((r - 0.5).abs() < 2e-3, "r = {r}");
        }
    }

    /// The per-level pass: every valid cell at one level, row by row.
    fn per_level_reference(grid: &ScalarGrid, level: f64) -> Vec<Vec<[f64; 2]>> {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut segs = Vec::new();
        for iy in 0..ny - 1 {
            for ix in 0..nx - 1 {
                let (i00, i10) = (iy * nx + ix, iy * nx + ix + 1);
                let (i01, i11) = (i00 + nx, i10 + nx);
                if [i00, i10, i01, i11].iter().all(|&i| grid.valid[i]) {
                    let v = &grid.values;
                    let edges = CellEdges {
                        bottom: 2 * i00,
                        top: 2 * i01,
                        left: 2 * i00 + 1,
                        right: 2 * i10 + 1,
                    };
                    let corners = [v[i00], v[i10], v[i11], v[i01]];
                    cell_segments(corners, level as f32, &edges, &mut segs);
                }
            }
        }
        join(&segs)
            .into_iter()
            .map(|ids| ids.into_iter().map(|e| crossing(grid, level, e)).collect())
            .collect()
    }

    #[test]
    fn one_pass_equals_per_level_on_random_field() {
        // Linear congruential noise on a coarse grid (many saddles), values
        // snapped to 1/8 so that levels tie with corners, some points masked
        // and a few valid NaN corners.
        let (nx, ny) = (67, 45);
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut values = Vec::with_capacity(nx * ny);
        let mut valid = Vec::with_capacity(nx * ny);
        for _ in 0..nx * ny {
            let r = next();
            let (v, ok) = match r {
                r if r < 0.03 => (0.0, false),
                r if r < 0.04 => (f32::NAN, true),
                _ => (((next() * 2.0 - 1.0) * 8.0).round() as f32 / 8.0, true),
            };
            values.push(v);
            valid.push(ok);
        }
        let g = ScalarGrid::new((-1.0, 2.0), (0.5, 1.5), nx, ny, values, valid);
        let levels = [0.25, -0.5, 0.0, 0.3, 0.25, f64::NAN, -0.9, 0.875, 2.0];
        let all = contour_levels(&g, &levels);
        assert_eq!(all.len(), levels.len());
        let mut total = 0;
        for (lines, &lv) in all.iter().zip(&levels) {
            let reference = per_level_reference(&g, lv);
            assert_eq!(lines, &reference, "level {lv}");
            assert_eq!(lines, &contour(&g, lv), "level {lv}");
            total += lines.len();
        }
        assert!(total > 100, "the field has many lines: {total}");
    }

    #[test]
    fn masked_cells_cut_lines() {
        let g = ScalarGrid::from_fn((-1.0, 1.0), (-1.0, 1.0), 41, 41, |x, y| {
            if x.abs() < 0.1 {
                f64::NAN
            } else {
                y
            }
        });
        let lines = contour(&g, 0.0);
        assert_eq!(lines.len(), 2, "the line y = 0 is cut by the masked band");
        for l in &lines {
            for p in l {
                assert!(p[1].abs() < 1e-9);
            }
        }
    }
}
