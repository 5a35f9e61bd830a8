//! Shape-space panels of evaluated fields (Figs 4, 5, 9, 12, 15): a heat
//! map with its colorbar, optional contours, vector arrows, and a gait loop.
//! Used by `snakephase field` and the figure catalogue.

use std::sync::Arc;

use rayon::prelude::*;

use super::colour::{colorbar_label, ColourScale, Sign};
use super::labels::joint_label;
use crate::field::{BodyRow, Component, Field, Values};
use crate::figure::{
    ticks, Colorbar, Colormap, Contours, Figure, Heatmap, Layer, Levels, Panel, PlotAxis, Polyline,
    Quiver, Rgba, ScalarGrid, Ticks, ValueRange,
};

/// What to draw over each field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FieldPanelOptions {
    /// Number of contour levels (0: none).
    pub contours: usize,
    /// Arrows for two-channel components (A_*, J_*) instead of a heat map
    /// of their magnitude.
    pub quiver: bool,
    /// A gait loop in the commanded plane, drawn with its direction.
    pub gait_loop: Option<Vec<[f64; 2]>>,
    /// Colormap; `None`: the colour rule's (`super::colour`): diverging
    /// RdBu about 0 for signed data, viridis from 0 for data of one sign.
    pub colormap: Option<Colormap>,
}

/// The sinusoidal gait α_i = o₁ + a₁ sin t, α_j = o₂ + a₂ sin(t + φ) over
/// one period, `n` segments (the closed loop repeats its first point).
#[must_use]
pub fn sinusoid_loop(
    offset1: f64,
    amp1: f64,
    offset2: f64,
    amp2: f64,
    phase_rad: f64,
    n: usize,
) -> Vec<[f64; 2]> {
    let n = n.max(8);
    (0..=n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            [
                offset1 + amp1 * t.sin(),
                offset2 + amp2 * (t + phase_rad).sin(),
            ]
        })
        .collect()
}

fn angle_axis(label: String, lo: f64, hi: f64) -> PlotAxis {
    let mut a = PlotAxis::new(label);
    if ticks::pi_multiples(lo, hi).len() >= 5 {
        a.ticks = Ticks::Pi;
    }
    a
}

/// Rounding level of a field's values, relative to its natural scale: a
/// field whose every valid value is below this times the scale (the link
/// length R for the x and y rows, whose units carry R; 1 otherwise) is
/// zero up to the rounding of its evaluation.
pub(crate) fn rounding_level(field: &Field) -> f64 {
    let eps = match field.values {
        Values::F32(_) => 1e-5,
        Values::F64(_) => 1e-10,
    };
    let scale = match field.component {
        Component::A(r) | Component::DA(r) | Component::TotalDA(r) if r != BodyRow::Theta => {
            field.grid.snake.link_length()
        }
        _ => 1.0,
    };
    eps * scale
}

/// The largest |value| of a field that is zero to rounding (every valid
/// value below 1e-10 (f64) or 1e-5 (f32) times its scale, the link length
/// for the x and y rows and 1 otherwise; e.g. dA_y, 0 analytically since
/// link 1's wheel forbids lateral motion, ±1e-12 as computed in f64);
/// `None` for a field with a value above it, or with no valid value.
#[must_use]
pub fn zero_to_rounding(field: &Field) -> Option<f64> {
    let ch = field.channels();
    let level = rounding_level(field);
    let mut largest = 0.0f64;
    let mut any = false;
    for (k, _) in field.valid.iter().enumerate().filter(|(_, ok)| **ok) {
        for c in 0..ch {
            let v = match &field.values {
                Values::F32(v) => f64::from(v[k * ch + c]),
                Values::F64(v) => v[k * ch + c],
            };
            if !v.is_finite() {
                continue;
            }
            any = true;
            largest = largest.max(v.abs());
            if largest > level {
                return None;
            }
        }
    }
    any.then_some(largest)
}

/// The panel of one field.
///
/// A field that is zero to rounding ([`zero_to_rounding`]) is drawn as 0,
/// flat at the neutral colour with no colour bar, and its title says so
/// with the largest |value|, rather than as rounding noise stretched over
/// a full colour range.
#[must_use]
pub(crate) fn field_panel(field: &Field, opts: &FieldPanelOptions) -> Panel {
    let g = &field.grid;
    let x = angle_axis(joint_label(g.commanded.first.number()), g.x.lo, g.x.hi);
    let y = angle_axis(joint_label(g.commanded.second.number()), g.y.lo, g.y.hi);
    let name = field.component.markup();
    let mut panel = Panel::new(x, y).equal_aspect().title(name.clone());
    let vector = field.channels() == 2;
    if let Some(largest) = zero_to_rounding(field) {
        let grid = Arc::new(channel_grid(field, 0));
        let heat = Heatmap::new(grid, Colormap::RED_BLUE, ValueRange::Fixed(-1.0, 1.0));
        panel = panel
            .title(format!("{name} = 0 to rounding (|{name}| ≤ {largest:.1e})"))
            .layer(Layer::Heatmap(heat));
    } else if vector && opts.quiver {
        panel = panel.layer(Layer::Quiver(quiver_of(field, 21)));
    } else {
        let grid = Arc::new(if vector {
            magnitude_grid(field)
        } else {
            channel_grid(field, 0)
        });
        // The one colour rule of fields (`super::colour`), resolved once
        // here: the heat map, its colour bar and the contours then share
        // the range without scanning the grid again.
        let data = grid
            .range()
            .map_or((0.0, 1.0), |(a, b)| (f64::from(a), f64::from(b)));
        let sign = Sign::of(data, rounding_level(field));
        let scale = ColourScale::with_table(sign, data, opts.colormap);
        panel = panel.layer(Layer::Heatmap(scale.heatmap(grid.clone())));
        if opts.contours > 0 {
            let mut c = Contours::new(grid, Levels::Count(opts.contours));
            c.range = Some(scale.range);
            panel = panel.layer(Layer::Contours(c));
        }
        let shown = if vector { format!("|{name}|") } else { name };
        let label = colorbar_label(field, &shown);
        panel = panel.colorbar(Colorbar::new(label));
    }
    if let Some(pts) = &opts.gait_loop {
        panel = panel.layer(Layer::Polyline(
            Polyline::new(pts.clone())
                .color(Rgba::BLACK)
                .width(2.2)
                .arrows(3)
                .start_marker(),
        ));
    }
    panel
}

/// One panel per field, side by side, each 550 × 470 logical px.
#[must_use]
pub fn field_figure(fields: &[Field], opts: &FieldPanelOptions) -> Figure {
    let n = fields.len().max(1);
    let mut fig = Figure::new(550 * n as u32, 470).grid(1, n);
    // matplotlib's default 10 pt at 100 dpi is 13.9 px; 13 px matches it.
    fig.font_size = 13.0;
    for (k, f) in fields.iter().enumerate() {
        fig = fig.panel(field_panel(f, opts).at(0, k));
    }
    fig
}

/// Channel `channel` of a field as a scalar grid (non-finite values are
/// masked).
#[must_use]
pub fn channel_grid(field: &Field, channel: usize) -> ScalarGrid {
    let ch = field.channels();
    let c = channel.min(ch - 1);
    let mut values = vec![0f32; field.nx() * field.ny()];
    let mut valid = vec![false; values.len()];
    values
        .par_chunks_mut(GRID_CHUNK)
        .zip(valid.par_chunks_mut(GRID_CHUNK))
        .enumerate()
        .for_each(|(k, (vs, oks))| {
            let ok_in = &field.valid[k * GRID_CHUNK..k * GRID_CHUNK + vs.len()];
            let at = k * GRID_CHUNK * ch + c;
            match &field.values {
                Values::F32(v) => fill_channel(&v[at..], ch, ok_in, vs, oks, |x| x),
                Values::F64(v) => fill_channel(&v[at..], ch, ok_in, vs, oks, |x| x as f32),
            }
        });
    grid_at(field, values, valid)
}

/// Every `stride`-th entry of `src` (from its first) as f32 into `values`,
/// valid where `ok_in` is and the value is finite (else 0): what
/// [`grid_of`] computes for one channel, in one branch-free pass.
fn fill_channel<T: Copy>(
    src: &[T],
    stride: usize,
    ok_in: &[bool],
    values: &mut [f32],
    valid: &mut [bool],
    to_f32: impl Fn(T) -> f32,
) {
    let points = src.iter().step_by(stride);
    for (((&x, &ok), v), out) in points.zip(ok_in).zip(values).zip(valid) {
        let x = to_f32(x);
        let good = ok && x.is_finite();
        *v = if good { x } else { 0.0 };
        *out = good;
    }
}

/// The Euclidean norm of a two-channel field (|A_x| for a vector component).
#[must_use]
pub(crate) fn magnitude_grid(field: &Field) -> ScalarGrid {
    grid_of(field, |v| v.iter().map(|c| c * c).sum::<f64>().sqrt())
}

/// Grid points per parallel task of [`grid_of`].
const GRID_CHUNK: usize = 1 << 14;

/// `f` of every point's channels; points with a masked or non-finite
/// result are masked. One parallel pass over the stored values.
fn grid_of(field: &Field, f: impl Fn(&[f64]) -> f64 + Sync) -> ScalarGrid {
    let (nx, ny, ch) = (field.nx(), field.ny(), field.channels());
    let n = nx * ny;
    let mut values = vec![0f32; n];
    let mut valid = vec![false; n];
    // Channels 1..=2 fit a fixed buffer; `ch` is 1 or 2.
    let point = |p: usize, buf: &mut [f64; 2]| -> Option<f32> {
        if !field.valid[p] {
            return None;
        }
        let b = &mut buf[..ch.min(2)];
        match &field.values {
            Values::F32(v) => {
                for (c, x) in b.iter_mut().enumerate() {
                    *x = f64::from(v[p * ch + c]);
                }
            }
            Values::F64(v) => b.copy_from_slice(&v[p * ch..p * ch + b.len()]),
        }
        let v = f(b) as f32;
        v.is_finite().then_some(v)
    };
    values
        .par_chunks_mut(GRID_CHUNK)
        .zip(valid.par_chunks_mut(GRID_CHUNK))
        .enumerate()
        .for_each(|(k, (vs, oks))| {
            let mut buf = [0.0; 2];
            for (j, (v, ok)) in vs.iter_mut().zip(oks.iter_mut()).enumerate() {
                if let Some(x) = point(k * GRID_CHUNK + j, &mut buf) {
                    *v = x;
                    *ok = true;
                }
            }
        });
    grid_at(field, values, valid)
}

/// A scalar grid on `field`'s axes.
fn grid_at(field: &Field, values: Vec<f32>, valid: Vec<bool>) -> ScalarGrid {
    ScalarGrid::new(
        (field.grid.x.lo, field.grid.x.hi),
        (field.grid.y.lo, field.grid.y.hi),
        field.nx(),
        field.ny(),
        values,
        valid,
    )
}

/// Arrows of a two-channel field: about `per_axis` along each axis, at
/// grid points (never interpolated), skipping masked points (Fig 12).
#[must_use]
pub fn quiver_of(field: &Field, per_axis: usize) -> Quiver {
    let per_axis = per_axis.max(2);
    let (nx, ny) = (field.nx(), field.ny());
    let sx = ((nx - 1) / (per_axis - 1)).max(1);
    let sy = ((ny - 1) / (per_axis - 1)).max(1);
    let mut arrows = Vec::new();
    // Centre the sub-grid in the field.
    let ox = ((nx - 1) % sx) / 2;
    let oy = ((ny - 1) % sy) / 2;
    for iy in (oy..ny).step_by(sy) {
        for ix in (ox..nx).step_by(sx) {
            let (Some(u), Some(v)) = (
                field.get(ix, iy, 0),
                field.get(ix, iy, 1.min(field.channels() - 1)),
            ) else {
                continue;
            };
            if u.is_finite() && v.is_finite() {
                arrows.push(([field.grid.x.at(ix), field.grid.y.at(iy)], [u, v]));
            }
        }
    }
    Quiver::new(
        arrows,
        [
            field.grid.x.step() * sx as f64,
            field.grid.y.step() * sy as f64,
        ],
    )
}

/// `fig` with " (rad)" added to every axis label that names no unit yet:
/// the shape-space axes of the catalogue's field figures are joint angles.
#[must_use]
pub fn angle_units(mut fig: Figure) -> Figure {
    for p in &mut fig.panels {
        for a in [&mut p.x, &mut p.y] {
            if !a.label.is_empty() && !a.label.contains('(') {
                a.label.push_str(" (rad)");
            }
        }
    }
    fig
}

/// `fig` with the contour levels of every panel at `n` quantiles of the
/// valid values (level k at quantile k/(n+1)): each band covers the same
/// area, so levels do not crowd where a field grows fast near a masked
/// singular border.
#[must_use]
pub fn quantile_contours(mut fig: Figure, n: usize) -> Figure {
    for p in &mut fig.panels {
        for l in &mut p.layers {
            if let Layer::Contours(c) = l {
                let mut v: Vec<f64> = c
                    .grid
                    .values
                    .iter()
                    .zip(&c.grid.valid)
                    .filter(|(x, ok)| **ok && x.is_finite())
                    .map(|(x, _)| f64::from(*x))
                    .collect();
                if v.is_empty() {
                    continue;
                }
                v.sort_by(f64::total_cmp);
                let mut levels: Vec<f64> = (1..=n)
                    .map(|k| v[(k * v.len() / (n + 1)).min(v.len() - 1)])
                    .collect();
                levels.dedup();
                c.levels = Levels::Given(levels);
            }
        }
    }
    fig
}

/// Colour limits of the heat maps of a field figure.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ColourLimits {
    /// Robust limits: the q and 1 − q quantiles of the valid values
    /// (q = 0.01: the 1st and 99th percentiles), symmetric about 0 when
    /// they straddle it; `None`: the panel's own range.
    pub quantile: Option<f64>,
    /// Lower limit (the field's units), overriding the one found.
    pub vmin: Option<f64>,
    /// Upper limit (the field's units), overriding the one found.
    pub vmax: Option<f64>,
}

/// `fig` with the colour limits `lim` on every heat map that has a colour
/// bar (its contours over the same range; a heat map drawn without one is
/// a field zero to rounding, flat on purpose); where valid values lie
/// outside the limits the colour bar's label ends in "(clipped)".
#[must_use]
pub fn with_colour_limits(mut fig: Figure, lim: ColourLimits) -> Figure {
    if lim == ColourLimits::default() {
        return fig;
    }
    for p in fig.panels.iter_mut().filter(|p| p.colorbar.is_some()) {
        let mut range = None;
        for l in &mut p.layers {
            if let Layer::Heatmap(h) = l {
                let found = lim
                    .quantile
                    .and_then(|q| super::run::robust_range(&h.grid, q))
                    .map_or_else(|| h.resolved_range(), |(r, _)| r);
                // The colour rule on the limits found, for the data's sign
                // class as the panel drew it.
                let shown = ColourScale {
                    colormap: h.colormap,
                    range: h.resolved_range(),
                };
                let rule = ColourScale::with_table(shown.sign(), found, Some(h.colormap)).range;
                let (lo, hi) = (lim.vmin.unwrap_or(rule.0), lim.vmax.unwrap_or(rule.1));
                h.range = ValueRange::Fixed(lo, hi);
                let (lo, hi) = h.resolved_range();
                let clipped = h.grid.range().is_some_and(|(a, b)| {
                    let tol = 1e-6 * (hi - lo);
                    f64::from(a) < lo - tol || f64::from(b) > hi + tol
                });
                range = Some(((lo, hi), clipped));
            }
        }
        let Some(((lo, hi), clipped)) = range else {
            continue;
        };
        for l in &mut p.layers {
            if let Layer::Contours(c) = l {
                c.range = Some((lo, hi));
            }
        }
        if let (true, Some(cb)) = (clipped, p.colorbar.as_mut()) {
            cb.label.push_str(" (clipped)");
        }
    }
    fig
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{cpu, Axis, ShapeGrid};
    use crate::model::{Commanded, Snake};

    /// dA_y is 0 analytically (link 1's wheel forbids lateral motion) and
    /// ±1e-15 as computed; dA_x of the same grid is not.
    #[test]
    fn a_field_zero_to_rounding_is_drawn_and_named_as_zero() {
        let snake = Snake::new(5, 0.2).unwrap();
        let cmd = Commanded::new(&snake, 2, 3).unwrap();
        let axis = Axis::new(-2.5, 2.5, 24).unwrap();
        let grid = ShapeGrid::new(snake, cmd, axis, axis);
        let dy = cpu::evaluate(&grid, Component::DA(BodyRow::Y), None).unwrap();
        let dx = cpu::evaluate(&grid, Component::DA(BodyRow::X), None).unwrap();
        let largest = zero_to_rounding(&dy).unwrap();
        assert!(largest < 1e-10 * 0.2, "{largest}");
        assert_eq!(zero_to_rounding(&dx), None);
        let opts = FieldPanelOptions::default();
        let (pz, px) = (field_panel(&dy, &opts), field_panel(&dx, &opts));
        assert!(pz.colorbar.is_none() && px.colorbar.is_some());
        assert!(
            pz.title
                .as_deref()
                .is_some_and(|t| t.contains("0 to rounding")),
            "{:?}",
            pz.title
        );
        // Colour limits leave the flat panel flat.
        let fig = with_colour_limits(
            field_figure(&[dy, dx], &opts),
            ColourLimits {
                quantile: Some(0.1),
                ..ColourLimits::default()
            },
        );
        let Some(Layer::Heatmap(h)) = fig.panels[0].layers.first() else {
            panic!("no heat map");
        };
        assert_eq!(h.range, ValueRange::Fixed(-1.0, 1.0));
    }

    /// The colour rule: a signed field on RdBu about 0, a non-negative one
    /// (a vector's magnitude, |dA_x|) on viridis from 0, a non-positive
    /// one on viridis to 0; colour bars carry the units, also under robust
    /// colour limits.
    #[test]
    fn field_colours_follow_the_sign_of_the_data() {
        let snake = Snake::new(3, 1.0).unwrap();
        let cmd = Commanded::new(&snake, 1, 2).unwrap();
        let axis = Axis::new(-2.5, 2.5, 32).unwrap();
        let grid = ShapeGrid::new(snake, cmd, axis, axis);
        let dx = cpu::evaluate(&grid, Component::DA(BodyRow::X), None).unwrap();
        let ax = cpu::evaluate(&grid, Component::A(BodyRow::X), None).unwrap();
        let signed_abs = |sign: f64| {
            let mut f = dx.clone();
            if let Values::F64(v) = &mut f.values {
                for x in v.iter_mut() {
                    *x = sign * x.abs();
                }
            }
            f
        };
        let heat = |p: &Panel| -> (Colormap, (f64, f64)) {
            p.layers
                .iter()
                .find_map(|l| match l {
                    Layer::Heatmap(h) => Some((h.colormap, h.resolved_range())),
                    _ => None,
                })
                .unwrap()
        };
        let opts = FieldPanelOptions::default();
        let limits = ColourLimits {
            quantile: Some(0.1),
            ..ColourLimits::default()
        };
        // dA_x of this robot is positive; negated over the left half of
        // the grid it is signed.
        let mut signed = dx.clone();
        let nx = signed.nx();
        if let Values::F64(v) = &mut signed.values {
            for (k, x) in v.iter_mut().enumerate() {
                if k % nx < nx / 2 {
                    *x = -*x;
                }
            }
        }
        let cases = [
            (signed, Sign::Signed, "R/rad²"),
            (ax, Sign::NonNegative, "R/rad"),
            (signed_abs(1.0), Sign::NonNegative, "R/rad²"),
            (signed_abs(-1.0), Sign::NonPositive, "R/rad²"),
        ];
        for (f, sign, unit) in cases {
            let plain = field_panel(&f, &opts);
            let robust = with_colour_limits(field_figure(std::slice::from_ref(&f), &opts), limits);
            for p in [&plain, &robust.panels[0]] {
                let (cmap, (lo, hi)) = heat(p);
                match sign {
                    Sign::Signed => {
                        assert_eq!(cmap, Colormap::RED_BLUE);
                        assert!((lo + hi).abs() < 1e-9 * hi, "{lo} {hi}");
                    }
                    Sign::NonNegative => {
                        assert_eq!(cmap, Colormap::VIRIDIS);
                        assert!(lo == 0.0 && hi > 0.0, "{lo} {hi}");
                    }
                    Sign::NonPositive => {
                        assert_eq!(cmap, Colormap::VIRIDIS);
                        assert!(hi == 0.0 && lo < 0.0, "{lo} {hi}");
                    }
                }
                let label = &p.colorbar.as_ref().unwrap().label;
                assert!(label.contains(&format!("({unit}")), "{label}");
            }
        }
    }
}
