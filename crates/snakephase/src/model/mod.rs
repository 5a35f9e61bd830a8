//! The robot: links, joints, the non-holonomic constraints (eqs 1–3), the
//! general solve for the local connection (eq 4), and the dynamics (eqs
//! 15–20). The paper's closed forms (eqs 9, 12, 13) test the general solve
//! from `tests/common/closed_forms.rs`. Knows nothing of grids or figures.

mod chain;
pub mod dual;
pub mod dynamics;
pub mod kinematics;

pub use kinematics::{Connection, ConnectionCurl, ConnectionWork, CurlWork, MAX_LINKS};

use thiserror::Error;

/// Errors of the robot model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// The number of links is outside 3..=32.
    #[error("the robot needs 3 to {max} links, got {got}", max = MAX_LINKS)]
    LinkCount {
        /// The number asked for.
        got: usize,
    },
    /// The link length is not a positive finite number.
    #[error("link length must be positive and finite, got {0}")]
    LinkLength(f64),
    /// A joint number outside 1..=m−1.
    #[error("joint a{joint} does not exist on a {links}-link robot (joints a1..a{last})", last = links - 1)]
    NoSuchJoint {
        /// 1-based joint number.
        joint: usize,
        /// Number of links.
        links: usize,
    },
    /// A joint number no robot has: 0, or at least [`MAX_LINKS`].
    #[error("there is no joint a{0}: joints are numbered from a1 (up to a{last} on a {MAX_LINKS}-link robot)", last = MAX_LINKS - 1)]
    JointNumber(usize),
    /// Text that is not a joint name (`a3` or `3`).
    #[error("'{0}' is not a joint name like a3 or 3")]
    JointName(String),
    /// The two commanded joints are the same.
    #[error("the two commanded joints must differ, got a{0} twice")]
    RepeatedJoint(usize),
    /// The joint-angle vector has the wrong length.
    #[error("expected {expected} joint angles, got {got}")]
    WrongJointCount {
        /// m − 1.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// The constraint system has (numerically) lost rank.
    #[error("singular configuration (normalised det {det_normalized:.3e})")]
    Singular {
        /// Row-normalised determinant of the constraint matrix.
        det_normalized: f64,
    },
}

/// A joint, by its 1-based number as in the paper (α_1 … α_{m−1}).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Joint(u8);

impl Joint {
    /// Joint α_`number` (1-based). Range is checked against a robot by
    /// [`Commanded::new`] and the callers that take a [`Snake`].
    ///
    /// # Errors
    /// [`ModelError::JointNumber`] if `number` is 0 or above 31.
    pub fn new(number: usize) -> Result<Self, ModelError> {
        if number == 0 || number >= MAX_LINKS {
            return Err(ModelError::JointNumber(number));
        }
        Ok(Self(number as u8))
    }

    /// The 1-based number.
    #[must_use]
    pub fn number(self) -> usize {
        self.0 as usize
    }

    /// The 0-based index into joint-angle vectors.
    #[must_use]
    pub fn index(self) -> usize {
        self.0 as usize - 1
    }
}

/// Parses `a3` or `3` (surrounding spaces ignored) as joint α_3.
impl std::str::FromStr for Joint {
    type Err = ModelError;

    fn from_str(text: &str) -> Result<Self, ModelError> {
        let t = text.trim();
        let number: usize = t
            .strip_prefix('a')
            .unwrap_or(t)
            .parse()
            .map_err(|_| ModelError::JointName(text.to_string()))?;
        Self::new(number)
    }
}

impl std::fmt::Display for Joint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a{}", self.0)
    }
}

/// The two commanded joints b_c = (α_i, α_j), in the order that fixes the
/// columns of A and the sign of the curls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Commanded {
    /// α_i, first column.
    pub first: Joint,
    /// α_j, second column.
    pub second: Joint,
}

impl Commanded {
    /// Joints `i` and `j` (1-based) of `snake`.
    ///
    /// # Errors
    /// A joint that the robot does not have, or the same joint twice.
    pub fn new(snake: &Snake, i: usize, j: usize) -> Result<Self, ModelError> {
        let first = snake.joint(i)?;
        let second = snake.joint(j)?;
        if i == j {
            return Err(ModelError::RepeatedJoint(i));
        }
        Ok(Self { first, second })
    }

    /// Whether the joint is one of the two commanded ones.
    #[must_use]
    pub fn contains(&self, joint: Joint) -> bool {
        self.first == joint || self.second == joint
    }
}

/// An m-link wheeled snake with identical links of length R and one wheel at
/// each link centre (Fig 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snake {
    links: usize,
    link_length: f64,
}

impl Snake {
    /// A robot with `links` links (3..=32) of length `link_length` (R).
    ///
    /// # Errors
    /// [`ModelError::LinkCount`] or [`ModelError::LinkLength`].
    pub fn new(links: usize, link_length: f64) -> Result<Self, ModelError> {
        if !(3..=MAX_LINKS).contains(&links) {
            return Err(ModelError::LinkCount { got: links });
        }
        if !(link_length.is_finite() && link_length > 0.0) {
            return Err(ModelError::LinkLength(link_length));
        }
        Ok(Self { links, link_length })
    }

    /// Number of links m.
    #[must_use]
    pub fn links(&self) -> usize {
        self.links
    }

    /// Number of joints m − 1.
    #[must_use]
    pub fn joints(&self) -> usize {
        self.links - 1
    }

    /// Link length R.
    #[must_use]
    pub fn link_length(&self) -> f64 {
        self.link_length
    }

    /// Joint α_`number` of this robot.
    ///
    /// # Errors
    /// [`ModelError::NoSuchJoint`] when `number` is not in 1..=m−1.
    pub fn joint(&self, number: usize) -> Result<Joint, ModelError> {
        if number == 0 || number > self.joints() {
            return Err(ModelError::NoSuchJoint {
                joint: number,
                links: self.links,
            });
        }
        Joint::new(number)
    }
}

#[cfg(test)]
mod tests;
