//! The colour rule of every heat map of a field or height function, and
//! the colour-bar labels with units.
//!
//! Signed data (values of both signs beyond rounding) is drawn on a
//! diverging table symmetric about 0, so that its middle colour is 0;
//! data of one sign on a sequential table from 0 to its extreme: [0, max]
//! for a non-negative field, [min, 0] for a non-positive one (its colour
//! bar then runs from min at the bottom to 0 at the top, ticks labelled).

use std::sync::Arc;

use crate::field::{BodyRow, Component, Field};
use crate::figure::{Colormap, Heatmap, ScalarGrid, ValueRange};

/// The signs of a field's values beyond rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    /// Values of both signs.
    Signed,
    /// No value below 0 (beyond rounding).
    NonNegative,
    /// No value above 0 (beyond rounding), some below.
    NonPositive,
}

impl Sign {
    /// The sign class of data spanning `(lo, hi)`, values within `tol` of 0
    /// counted as 0.
    #[must_use]
    pub(crate) fn of(data: (f64, f64), tol: f64) -> Self {
        let tol = tol.max(0.0);
        match (data.0 < -tol, data.1 > tol) {
            (true, true) => Self::Signed,
            (true, false) => Self::NonPositive,
            _ => Self::NonNegative,
        }
    }
}

/// A colour table and the value range mapped onto it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourScale {
    /// The table.
    pub colormap: Colormap,
    /// [lo, hi] mapped onto the table's ends.
    pub range: (f64, f64),
}

impl ColourScale {
    /// The rule: data spanning `data` (its valid extremes) with colour
    /// limits `limits` (the extremes themselves, or robust quantiles),
    /// values within `tol` of 0 counted as 0. Signed data: RdBu over
    /// [−m, m], m the larger |limit|; one sign: viridis from 0 to the
    /// limit on that side.
    #[must_use]
    pub(crate) fn of(data: (f64, f64), limits: (f64, f64), tol: f64) -> Self {
        Self::with_table(Sign::of(data, tol), limits, None)
    }

    /// The rule for data of sign class `sign`, with `table` in place of the
    /// rule's table where given: a diverging table always gets a range
    /// symmetric about 0 (its middle is 0), a sequential one over signed
    /// data the limits themselves.
    #[must_use]
    pub(crate) fn with_table(sign: Sign, limits: (f64, f64), table: Option<Colormap>) -> Self {
        let (lo, hi) = limits;
        let tiny = 1e-12;
        let m = lo.abs().max(hi.abs()).max(tiny);
        let colormap = table.unwrap_or(match sign {
            Sign::Signed => Colormap::RED_BLUE,
            _ => Colormap::VIRIDIS,
        });
        let range = if colormap.is_diverging() {
            (-m, m)
        } else {
            match sign {
                Sign::Signed => (lo, hi.max(lo + tiny)),
                Sign::NonPositive => (lo.min(-tiny), 0.0),
                Sign::NonNegative => (0.0, hi.max(tiny)),
            }
        };
        Self { colormap, range }
    }

    /// The sign class this scale was made for, read from its range: a
    /// range from 0 is non-negative data, one to 0 non-positive.
    #[must_use]
    pub(crate) fn sign(self) -> Sign {
        let (lo, hi) = self.range;
        if lo == 0.0 {
            Sign::NonNegative
        } else if hi == 0.0 {
            Sign::NonPositive
        } else {
            Sign::Signed
        }
    }

    /// A heat map of `grid` by the rule over its valid values (values
    /// within `tol` of 0 counted as 0).
    #[must_use]
    pub fn heatmap_of(grid: Arc<ScalarGrid>, tol: f64) -> Heatmap {
        let data = grid
            .range()
            .map_or((-1.0, 1.0), |(a, b)| (f64::from(a), f64::from(b)));
        Self::of(data, data, tol).heatmap(grid)
    }

    /// A heat map of `grid` on this scale.
    #[must_use]
    pub(crate) fn heatmap(self, grid: Arc<ScalarGrid>) -> Heatmap {
        Heatmap::new(
            grid,
            self.colormap,
            ValueRange::Fixed(self.range.0, self.range.1),
        )
    }
}

/// Whether a grid has valid values outside `range` (beyond a millionth of
/// its span): those are clipped in the picture.
#[must_use]
pub(crate) fn clipped(grid: &ScalarGrid, range: (f64, f64)) -> bool {
    let tol = 1e-6 * (range.1 - range.0).abs();
    grid.range()
        .is_some_and(|(a, b)| f64::from(a) < range.0 - tol || f64::from(b) > range.1 + tol)
}

/// The unit of a field component: the connection A is body displacement
/// per rad of shape change (R/rad for x and y, rad/rad for θ), its curls
/// dA and DA per rad² (R/rad², and rad/rad² = 1/rad for θ), the passive
/// joint's Jacobian row J rad/rad and its curl dJ 1/rad; det is
/// dimensionless.
#[must_use]
pub(crate) fn component_unit(c: Component) -> &'static str {
    match c {
        Component::A(BodyRow::Theta) | Component::J(_) => "rad/rad",
        Component::A(_) => "R/rad",
        Component::DA(BodyRow::Theta) | Component::TotalDA(BodyRow::Theta) | Component::DJ(_) => {
            "1/rad"
        }
        Component::DA(_) | Component::TotalDA(_) => "R/rad²",
        Component::Det => "dimensionless",
    }
}

/// The colour-bar label of a field drawn as `shown` (its name, or `|name|`
/// for a vector's magnitude): `dA_x (R/rad²)`, and for values shown as
/// atan(k·v)/k `dA_x (R/rad², arctan-scaled, k = 0.5)`.
#[must_use]
pub(crate) fn colorbar_label(field: &Field, shown: &str) -> String {
    let unit = component_unit(field.component);
    match field.arctan {
        Some(k) => format!("{shown} ({unit}, arctan-scaled, k = {})", trim(k.0)),
        None => format!("{shown} ({unit})"),
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sign_is_sequential_from_zero_and_signed_is_diverging_about_zero() {
        let pos = ColourScale::of((0.5, 4.0), (0.5, 4.0), 1e-9);
        assert_eq!(pos.colormap, Colormap::VIRIDIS);
        assert_eq!(pos.range, (0.0, 4.0));
        let neg = ColourScale::of((-3.0, -0.2), (-3.0, -0.2), 1e-9);
        assert_eq!(neg.colormap, Colormap::VIRIDIS);
        assert_eq!(neg.range, (-3.0, 0.0));
        let signed = ColourScale::of((-1.0, 4.0), (-1.0, 4.0), 1e-9);
        assert_eq!(signed.colormap, Colormap::RED_BLUE);
        assert_eq!(signed.range, (-4.0, 4.0));
        // Negative values no larger than rounding leave the data one-signed.
        let rounded = ColourScale::of((-1e-12, 2.0), (-1e-12, 2.0), 1e-10);
        assert_eq!(rounded.colormap, Colormap::VIRIDIS);
        assert_eq!(rounded.range, (0.0, 2.0));
        for s in [pos, neg, signed] {
            assert_eq!(ColourScale::with_table(s.sign(), s.range, None), s);
        }
        // A chosen diverging table stays centred on 0.
        let d = ColourScale::with_table(Sign::NonNegative, (0.5, 4.0), Some(Colormap::PuOr));
        assert_eq!(d.range, (-4.0, 4.0));
    }

    #[test]
    fn units_follow_the_quantity() {
        assert_eq!(component_unit(Component::DA(BodyRow::X)), "R/rad²");
        assert_eq!(component_unit(Component::DA(BodyRow::Theta)), "1/rad");
        assert_eq!(component_unit(Component::TotalDA(BodyRow::Theta)), "1/rad");
        assert_eq!(component_unit(Component::A(BodyRow::Y)), "R/rad");
        assert_eq!(component_unit(Component::Det), "dimensionless");
    }
}
