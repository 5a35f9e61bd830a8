//! Marching squares: iso-lines of a [`ScalarGrid`] as polylines in data
//! coordinates. Cells with a masked corner are skipped (the line stops at
//! the mask); saddle cells are resolved by the cell-centre average.
//! Segments are joined into polylines through shared cell-edge crossings.

use std::collections::HashMap;

use super::ScalarGrid;

/// Crossing id of a cell edge: 2·(iy·nx + ix) for the horizontal edge from
/// (ix, iy) to (ix+1, iy), +1 for the vertical edge from (ix, iy) to (ix, iy+1).
type EdgeId = usize;

/// Iso-lines of `grid` at `level`, each an open or closed polyline (a closed
/// one repeats its first point at the end).
#[must_use]
pub fn contour(grid: &ScalarGrid, level: f64) -> Vec<Vec<[f64; 2]>> {
    let (nx, ny) = (grid.nx, grid.ny);
    if nx < 2 || ny < 2 {
        return Vec::new();
    }
    let lv = level as f32;
    let v = |ix: usize, iy: usize| grid.values[iy * nx + ix];
    let hx = (grid.x.1 - grid.x.0) / (nx - 1) as f64;
    let hy = (grid.y.1 - grid.y.0) / (ny - 1) as f64;
    // Point where an edge crosses the level.
    let point = |e: EdgeId| -> [f64; 2] {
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
    };
    let mut segs: Vec<(EdgeId, EdgeId)> = Vec::new();
    let (vals, valid) = (&grid.values[..], &grid.valid[..]);
    for iy in 0..ny - 1 {
        let (r0, r1) = (iy * nx, (iy + 1) * nx);
        for ix in 0..nx - 1 {
            let (i00, i10, i01, i11) = (r0 + ix, r0 + ix + 1, r1 + ix, r1 + ix + 1);
            let (a, b, c, d) = (vals[i00], vals[i10], vals[i11], vals[i01]);
            let case = usize::from(a >= lv)
                | usize::from(b >= lv) << 1
                | usize::from(c >= lv) << 2
                | usize::from(d >= lv) << 3;
            if case == 0 || case == 15 {
                continue;
            }
            if !(valid[i00] && valid[i10] && valid[i01] && valid[i11]) {
                continue;
            }
            let bottom = 2 * (iy * nx + ix);
            let top = 2 * ((iy + 1) * nx + ix);
            let left = 2 * (iy * nx + ix) + 1;
            let right = 2 * (iy * nx + ix + 1) + 1;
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
    }
    join(&segs)
        .into_iter()
        .map(|ids| ids.into_iter().map(point).collect())
        .collect()
}

/// Joins segments sharing an edge crossing into chains of crossings.
fn join(segs: &[(EdgeId, EdgeId)]) -> Vec<Vec<EdgeId>> {
    let mut at: HashMap<EdgeId, Vec<usize>> = HashMap::with_capacity(segs.len() * 2);
    for (k, &(a, b)) in segs.iter().enumerate() {
        at.entry(a).or_default().push(k);
        at.entry(b).or_default().push(k);
    }
    let mut used = vec![false; segs.len()];
    let other = |k: usize, e: EdgeId| if segs[k].0 == e { segs[k].1 } else { segs[k].0 };
    let next_unused = |e: EdgeId, used: &[bool]| -> Option<usize> {
        at.get(&e)?.iter().copied().find(|&k| !used[k])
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
        let mut e = b;
        while let Some(k) = next_unused(e, &used) {
            used[k] = true;
            e = other(k, e);
            fwd.push(e);
        }
        let mut back = Vec::new();
        let mut e = a;
        while let Some(k) = next_unused(e, &used) {
            used[k] = true;
            e = other(k, e);
            back.push(e);
        }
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
