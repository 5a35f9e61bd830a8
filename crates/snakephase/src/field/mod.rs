//! Shape-space grids and the fields evaluated on them.
//!
//! A [`ShapeGrid`] names two commanded joints (α_i, α_j), a range and a
//! resolution per axis (both end points included), and a slice value for
//! every other joint: a constant or an affine expression of α_i and α_j. A
//! [`Field`] holds one [`Component`] over that grid, row-major with element
//! `[iy][ix]` at α_i = lo_i + ix·h_i, α_j = lo_j + iy·h_j, and a validity
//! mask for the points where the constraint system is singular or a value is
//! not finite. The CPU reference evaluator lives in [`cpu`]; the GPU twin in
//! `gpu::field_pass`.

pub mod area;
pub mod cpu;
pub mod slice;

use crate::model::{Commanded, Joint, ModelError, Snake};
use thiserror::Error;

pub use slice::Slice;

/// Errors in building a grid or evaluating a field.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FieldError {
    /// The robot or joint choice is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A slice expression is invalid.
    #[error(transparent)]
    Slice(#[from] slice::SliceError),
    /// An axis has fewer than two points.
    #[error("resolution must be at least 2 points per axis, got {0}")]
    Resolution(usize),
    /// An axis range is empty, reversed or not finite.
    #[error("range {lo}:{hi} is not a finite interval with lo < hi")]
    Range {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A slice value was given for a commanded joint.
    #[error("joint {0} is commanded: it is a grid axis and cannot be set")]
    SliceOnCommanded(Joint),
    /// A component names a passive joint that is commanded or absent.
    #[error("component {component} needs a passive joint, but {joint} is {why}")]
    NotPassive {
        /// The component as typed.
        component: String,
        /// The joint.
        joint: usize,
        /// "commanded" or "not a joint of this robot".
        why: &'static str,
    },
    /// An unknown component name.
    #[error("unknown component '{0}' (expected A_x, A_y, A_theta, dA_x, dA_y, dA_theta, DA_x, DA_y, DA_theta, J_k, dJ_k or det)")]
    UnknownComponent(String),
    /// A loop for an area integral is degenerate (too few points, no area,
    /// too coarse a grid).
    #[error("area integral: {0}")]
    Loop(&'static str),
    /// A loop for an area integral encloses or touches a singular
    /// configuration (the region splits, and the estimate does not hold).
    #[error("the loop encloses or touches a singular configuration near ({a_i:.4}, {a_j:.4}) rad")]
    SingularInside {
        /// α_i of the point, rad.
        a_i: f64,
        /// α_j of the point, rad.
        a_j: f64,
    },
    /// The grid does not fit the memory budget and tiling was refused.
    #[error("a {nx}x{ny} grid needs {need_mib} MiB, over the {budget_mib} MiB budget, and tiling is off")]
    OverBudget {
        /// Points along α_i.
        nx: usize,
        /// Points along α_j.
        ny: usize,
        /// Memory needed.
        need_mib: u64,
        /// The budget.
        budget_mib: u64,
    },
}

/// A row of the body-velocity map ξ = −A ḃ_c.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BodyRow {
    /// ξ_x, forward.
    X,
    /// ξ_y, lateral (zero: the proximal wheel forbids it).
    Y,
    /// ξ_θ, rotation.
    Theta,
}

impl BodyRow {
    /// Row index into −A.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
            Self::Theta => 2,
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            Self::X => "x",
            Self::Y => "y",
            Self::Theta => "theta",
        }
    }
}

/// A quantity evaluated over the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Component {
    /// Both columns of one row of −A (a vector field, Fig 12).
    A(BodyRow),
    /// The curl of that row in the commanded plane (height function, Fig 4).
    DA(BodyRow),
    /// The total Lie bracket of that row, D(−A) = d(−A) + [X₁, X₂] with
    /// X = −A (corrected height function; see
    /// [`crate::model::ConnectionCurl::total_curl`]): the net body-frame
    /// displacement per unit area of a small counter-clockwise loop.
    TotalDA(BodyRow),
    /// The Jacobian row of a passive joint (vector field).
    J(Joint),
    /// The curl of that row (Jacobian exterior derivative, Figs 5 and 9).
    DJ(Joint),
    /// Row-normalised determinant of the constraint matrix: 0 where singular.
    Det,
}

impl Component {
    /// Parses `A_x`, `dA_theta`, `DA_theta`, `J_3`, `dJ_3`, `det` (case of the
    /// leading letters as written here; `th` and `θ` are accepted for theta).
    ///
    /// # Errors
    /// [`FieldError::UnknownComponent`].
    pub fn parse(s: &str) -> Result<Self, FieldError> {
        let unknown = || FieldError::UnknownComponent(s.to_string());
        let row = |r: &str| match r {
            "x" => Some(BodyRow::X),
            "y" => Some(BodyRow::Y),
            "theta" | "th" | "θ" => Some(BodyRow::Theta),
            _ => None,
        };
        let joint = |r: &str| -> Result<Joint, FieldError> {
            let r = r.strip_prefix('a').unwrap_or(r);
            let n: usize = r.parse().map_err(|_| unknown())?;
            Joint::new(n).map_err(|_| unknown())
        };
        if s == "det" {
            return Ok(Self::Det);
        }
        if let Some(r) = s.strip_prefix("dA_") {
            return row(r).map(Self::DA).ok_or_else(unknown);
        }
        if let Some(r) = s.strip_prefix("DA_") {
            return row(r).map(Self::TotalDA).ok_or_else(unknown);
        }
        if let Some(r) = s.strip_prefix("A_") {
            return row(r).map(Self::A).ok_or_else(unknown);
        }
        if let Some(r) = s.strip_prefix("dJ_") {
            return joint(r).map(Self::DJ);
        }
        if let Some(r) = s.strip_prefix("J_") {
            return joint(r).map(Self::J);
        }
        Err(unknown())
    }

    /// Values per grid point: 2 for the vector fields, 1 otherwise.
    #[must_use]
    pub fn channels(self) -> usize {
        match self {
            Self::A(_) | Self::J(_) => 2,
            _ => 1,
        }
    }

    /// The display name in figure markup: `dA_x`, `dA_θ`, `A_θ`, `dJ_3`,
    /// `det`.
    #[must_use]
    pub fn markup(self) -> String {
        self.name().replace("theta", "θ")
    }

    /// The canonical name, as [`Component::parse`] reads it.
    #[must_use]
    pub fn name(self) -> String {
        match self {
            Self::A(r) => format!("A_{}", r.suffix()),
            Self::DA(r) => format!("dA_{}", r.suffix()),
            Self::TotalDA(r) => format!("DA_{}", r.suffix()),
            Self::J(j) => format!("J_{}", j.number()),
            Self::DJ(j) => format!("dJ_{}", j.number()),
            Self::Det => "det".to_string(),
        }
    }

    /// The passive joint this component needs, if any.
    #[must_use]
    pub(crate) fn passive_joint(self) -> Option<Joint> {
        match self {
            Self::J(j) | Self::DJ(j) => Some(j),
            _ => None,
        }
    }
}

/// One grid axis: `n` points from `lo` to `hi`, both included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// First point (radians).
    pub lo: f64,
    /// Last point (radians).
    pub hi: f64,
    /// Number of points (≥ 2).
    pub n: usize,
}

impl Axis {
    /// A checked axis.
    ///
    /// # Errors
    /// [`FieldError::Range`] or [`FieldError::Resolution`].
    pub fn new(lo: f64, hi: f64, n: usize) -> Result<Self, FieldError> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(FieldError::Range { lo, hi });
        }
        if n < 2 {
            return Err(FieldError::Resolution(n));
        }
        Ok(Self { lo, hi, n })
    }

    /// Spacing h = (hi − lo)/(n − 1).
    #[must_use]
    pub(crate) fn step(&self) -> f64 {
        (self.hi - self.lo) / (self.n - 1) as f64
    }

    /// Coordinate of point `i`.
    #[must_use]
    pub fn at(&self, i: usize) -> f64 {
        self.lo + i as f64 * self.step()
    }
}

/// A dense grid over the plane of two commanded joints.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeGrid {
    /// The robot.
    pub snake: Snake,
    /// The commanded pair (α_i, α_j).
    pub commanded: Commanded,
    /// Axis of α_i (x, columns).
    pub x: Axis,
    /// Axis of α_j (y, rows).
    pub y: Axis,
    /// One slice per joint (index = joint index); commanded joints hold
    /// [`Slice::Commanded`].
    pub slices: Vec<Slice>,
}

impl ShapeGrid {
    /// A grid with every non-commanded joint at 0; set slices with
    /// [`ShapeGrid::with_slice`].
    #[must_use]
    pub fn new(snake: Snake, commanded: Commanded, x: Axis, y: Axis) -> Self {
        let slices = (0..snake.joints())
            .map(|l| {
                if l == commanded.first.index() || l == commanded.second.index() {
                    Slice::Commanded
                } else {
                    Slice::constant(0.0)
                }
            })
            .collect();
        Self {
            snake,
            commanded,
            x,
            y,
            slices,
        }
    }

    /// Sets the slice value of a non-commanded joint.
    ///
    /// # Errors
    /// [`FieldError::SliceOnCommanded`], or [`ModelError::NoSuchJoint`].
    pub fn with_slice(mut self, joint: Joint, slice: Slice) -> Result<Self, FieldError> {
        self.snake.joint(joint.number())?;
        if self.commanded.contains(joint) {
            return Err(FieldError::SliceOnCommanded(joint));
        }
        self.slices[joint.index()] = slice;
        Ok(self)
    }

    /// Checks that `component` is meaningful on this grid.
    ///
    /// # Errors
    /// [`FieldError::NotPassive`] for J/dJ of a commanded or absent joint.
    pub fn check_component(&self, component: Component) -> Result<(), FieldError> {
        if let Some(j) = component.passive_joint() {
            let why = if j.number() > self.snake.joints() {
                Some("not a joint of this robot")
            } else if self.commanded.contains(j) {
                Some("commanded")
            } else {
                None
            };
            if let Some(why) = why {
                return Err(FieldError::NotPassive {
                    component: component.name(),
                    joint: j.number(),
                    why,
                });
            }
        }
        Ok(())
    }

    /// Number of grid points.
    #[must_use]
    pub fn points(&self) -> usize {
        self.x.n * self.y.n
    }

    /// The full joint-angle vector at grid point (ix, iy).
    #[must_use]
    pub fn angles_at(&self, ix: usize, iy: usize) -> Vec<f64> {
        let (ai, aj) = (self.x.at(ix), self.y.at(iy));
        self.slices
            .iter()
            .enumerate()
            .map(|(l, s)| match s {
                Slice::Commanded if l == self.commanded.first.index() => ai,
                Slice::Commanded => aj,
                Slice::Affine { c0, ci, cj } => c0 + ci * ai + cj * aj,
            })
            .collect()
    }
}

/// Field values in the precision they were computed in.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Computed in f32 (GPU default).
    F32(Vec<f32>),
    /// Computed in f64 (CPU reference, GPU with SHADER_F64).
    F64(Vec<f64>),
}

/// Floating-point precision of an evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// 32-bit.
    F32,
    /// 64-bit.
    F64,
}

/// Display scaling applied to the values: v ↦ (1/k)·atan(k·v) (the paper's
/// footnote on Figs 4, 5, 9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arctan(pub f64);

impl Arctan {
    /// Applies the scaling.
    #[must_use]
    pub fn apply(self, v: f64) -> f64 {
        (self.0 * v).atan() / self.0
    }

    /// Applies the scaling to f32 `values` in place, in f32 eight at a time
    /// (`wide`'s vectorised atan, after Agner Fog's vector class library):
    /// within a few f32 ulps of [`Arctan::apply`] rounded to f32, several
    /// times faster than libm's f64 atan per value.
    pub fn apply_f32(self, values: &mut [f32]) {
        use wide::f32x8;
        let k = self.0 as f32;
        let (kv, inv) = (f32x8::splat(k), f32x8::splat(1.0 / k));
        let mut lanes = values.chunks_exact_mut(8);
        for x in &mut lanes {
            let mut v = [0f32; 8];
            v.copy_from_slice(x);
            x.copy_from_slice(&((kv * f32x8::from(v)).atan() * inv).to_array());
        }
        for x in lanes.into_remainder() {
            *x = (k * *x).atan() / k;
        }
    }
}

/// One component over a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// The grid it was evaluated on.
    pub grid: ShapeGrid,
    /// What was evaluated.
    pub component: Component,
    /// Display scaling applied, if any.
    pub arctan: Option<Arctan>,
    /// `ny × nx × channels` values, row-major; invalid points hold 0.
    pub values: Values,
    /// `ny × nx`: true where the value is valid.
    pub valid: Vec<bool>,
}

impl Field {
    /// Points along α_i.
    #[must_use]
    pub fn nx(&self) -> usize {
        self.grid.x.n
    }

    /// Points along α_j.
    #[must_use]
    pub fn ny(&self) -> usize {
        self.grid.y.n
    }

    /// Values per point.
    #[must_use]
    pub fn channels(&self) -> usize {
        self.component.channels()
    }

    /// Precision of the stored values.
    #[must_use]
    pub fn precision(&self) -> Precision {
        match self.values {
            Values::F32(_) => Precision::F32,
            Values::F64(_) => Precision::F64,
        }
    }

    /// Value of channel `c` at (ix, iy), or `None` where masked.
    #[must_use]
    pub fn get(&self, ix: usize, iy: usize, c: usize) -> Option<f64> {
        let p = iy * self.nx() + ix;
        if !self.valid[p] {
            return None;
        }
        let i = p * self.channels() + c;
        Some(match &self.values {
            Values::F32(v) => f64::from(v[i]),
            Values::F64(v) => v[i],
        })
    }

    /// Smallest and largest valid value of channel `c`, if any point is valid.
    #[must_use]
    pub fn range(&self, c: usize) -> Option<(f64, f64)> {
        let mut out: Option<(f64, f64)> = None;
        for iy in 0..self.ny() {
            for ix in 0..self.nx() {
                if let Some(v) = self.get(ix, iy, c) {
                    out = Some(match out {
                        None => (v, v),
                        Some((lo, hi)) => (lo.min(v), hi.max(v)),
                    });
                }
            }
        }
        out
    }

    /// Fraction of grid points that are valid.
    #[must_use]
    pub fn valid_fraction(&self) -> f64 {
        self.valid.iter().filter(|&&v| v).count() as f64 / self.valid.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::Arctan;

    #[test]
    fn f32_scaling_matches_the_f64_one_to_a_few_ulps() {
        // Values from 1e-6 to 1e6 of both signs, zero, and a remainder
        // that is not a multiple of eight.
        let mut values = vec![0.0f32];
        for e in -60..=60 {
            let m = 10f32.powf(e as f32 / 10.0);
            values.extend([m, -m, 1.37 * m, -0.61 * m]);
        }
        values.push(3.0);
        assert_ne!(values.len() % 8, 0);
        for k in [0.5, 1.0, 10.0, 37.5] {
            let a = Arctan(k);
            let mut out = values.clone();
            a.apply_f32(&mut out);
            for (&v, &got) in values.iter().zip(&out) {
                let want = a.apply(f64::from(v));
                let ulp = f64::from(f32::EPSILON) * want.abs().max(f64::from(f32::MIN_POSITIVE));
                assert!(
                    (f64::from(got) - want).abs() <= 4.0 * ulp,
                    "k {k} v {v}: {got} against {want}"
                );
            }
        }
    }
}
