//! Body frames: where the robot's pose is read. The simulators carry the
//! world pose g of link 1 (the paper's body frame); a designer may ask for
//! the displacement of another link, or of the links' centre of mass. Each
//! frame is a shape-dependent offset h(b) from link 1, so its world pose is
//! g·h(b), and over a gait cycle that returns the shape (b(T) = b(0), a
//! periodic orbit) the displacement in the frame is the conjugate
//! h(b₀)⁻¹ · Δ₁ · h(b₀) of link 1's.

use std::fmt;
use std::str::FromStr;

use super::{compose, relative, Trajectory};
use crate::model::Snake;

/// A frame attached to the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BodyFrame {
    /// The frame of link K (1-based) at its centre, x along the link.
    Link(usize),
    /// The centre of mass of the links (identical links: the mean of the
    /// link centres), oriented at the mean link angle.
    Com,
    /// Link 1's frame, the paper's (the default).
    #[default]
    Head,
}

/// A frame that does not exist on the robot, or text that names none.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Not `link:K` or `com`.
    #[error("frame '{0}' must be link:K (K a link number) or com")]
    Form(String),
    /// A link beyond the robot's.
    #[error("frame link:{link} does not exist on a {links}-link robot (links 1..{links})")]
    NoSuchLink {
        /// The link asked for.
        link: usize,
        /// Links of the robot.
        links: usize,
    },
}

impl FromStr for BodyFrame {
    type Err = FrameError;

    /// `link:K` (K ≥ 1) or `com`, case-insensitive.
    fn from_str(s: &str) -> Result<Self, FrameError> {
        let t = s.trim().to_ascii_lowercase();
        if t == "com" {
            return Ok(Self::Com);
        }
        match t.strip_prefix("link:").map(str::parse::<usize>) {
            Some(Ok(1)) => Ok(Self::Head),
            Some(Ok(k)) if k >= 1 => Ok(Self::Link(k)),
            _ => Err(FrameError::Form(s.to_string())),
        }
    }
}

impl fmt::Display for BodyFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Head => write!(f, "link:1"),
            Self::Link(k) => write!(f, "link:{k}"),
            Self::Com => write!(f, "com"),
        }
    }
}

impl BodyFrame {
    /// Checks the frame against a robot.
    ///
    /// # Errors
    /// [`FrameError::NoSuchLink`] for a link beyond the robot's.
    pub fn check(self, snake: &Snake) -> Result<Self, FrameError> {
        match self {
            Self::Link(k) if k > snake.links() => Err(FrameError::NoSuchLink {
                link: k,
                links: snake.links(),
            }),
            f => Ok(f),
        }
    }

    /// Whether this is link 1's frame.
    #[must_use]
    pub fn is_head(self) -> bool {
        matches!(self, Self::Head | Self::Link(1))
    }

    /// The frame's pose h(b) in link 1's frame (x, y in units of R's
    /// length, θ in rad) at joint angles `b_rad`. A link number beyond the
    /// robot's reads its last link.
    #[must_use]
    pub(crate) fn offset(self, snake: &Snake, b_rad: &[f64]) -> [f64; 3] {
        match self {
            Self::Head | Self::Link(1) => [0.0; 3],
            Self::Link(k) => {
                let poses = snake.link_poses_body(b_rad);
                let last = poses.len() - 1;
                poses[(k - 1).min(last)]
            }
            Self::Com => {
                let poses = snake.link_poses_body(b_rad);
                let n = poses.len() as f64;
                let mut mean = [0.0; 3];
                for p in &poses {
                    for (m, v) in mean.iter_mut().zip(p) {
                        *m += v / n;
                    }
                }
                mean
            }
        }
    }

    /// The frame's world pose given link 1's world pose `g_world` and the
    /// joint angles.
    #[must_use]
    pub(crate) fn world_pose(self, snake: &Snake, g_world: [f64; 3], b_rad: &[f64]) -> [f64; 3] {
        compose(g_world, self.offset(snake, b_rad))
    }

    /// A displacement Δ₁ of link 1 over a cycle that returns the shape to
    /// `b_rad`, expressed for this frame: h⁻¹ Δ₁ h with h = h(b).
    #[must_use]
    pub(crate) fn conjugate(self, snake: &Snake, b_rad: &[f64], delta_head: [f64; 3]) -> [f64; 3] {
        let h = self.offset(snake, b_rad);
        relative(h, compose(delta_head, h))
    }

    /// The frame's body velocity from link 1's body velocity `xi_head`,
    /// the joint angles and their rates: ξ_F = h⁻¹ ξ₁ h + h⁻¹ ḣ, with ḣ
    /// the derivative of the offset along ḃ (central differences of the
    /// closed-form offset, step 1e-6 rad: error ~1e-12 of the rate).
    #[must_use]
    pub(crate) fn body_velocity(
        self,
        snake: &Snake,
        b_rad: &[f64],
        b_rate: &[f64],
        xi_head: [f64; 3],
    ) -> [f64; 3] {
        if self.is_head() {
            return xi_head;
        }
        let h = self.offset(snake, b_rad);
        let step = 1e-6;
        let shifted = |sign: f64| -> Vec<f64> {
            b_rad
                .iter()
                .zip(b_rate)
                .map(|(b, r)| b + sign * step * r)
                .collect()
        };
        let (hp, hm) = (
            self.offset(snake, &shifted(1.0)),
            self.offset(snake, &shifted(-1.0)),
        );
        let hdot: [f64; 3] = std::array::from_fn(|i| (hp[i] - hm[i]) / (2.0 * step));
        // Velocity of the frame's origin in link 1's axes: v₁ + ω₁ × p + ṗ.
        let (vx, vy, w) = (xi_head[0], xi_head[1], xi_head[2]);
        let ux = vx - w * h[1] + hdot[0];
        let uy = vy + w * h[0] + hdot[1];
        let (s, c) = h[2].sin_cos();
        [c * ux + s * uy, -s * ux + c * uy, w + hdot[2]]
    }
}

/// A run's samples read in `frame`: the trajectory with the frame's world
/// pose in place of link 1's, and the frame's body-velocity integral
/// ζ_F(t) = ∫ ξ_F dt (trapezoid rule over the samples, from ξ of link 1
/// per sample: error O(dt_out²)).
#[must_use]
pub fn in_frame(
    frame: BodyFrame,
    snake: &Snake,
    tr: &Trajectory,
    xi_head: &[[f64; 3]],
) -> (Trajectory, Vec<[f64; 3]>) {
    let mut out = tr.clone();
    for (g, b) in out.g_world.iter_mut().zip(&tr.b_rad) {
        *g = frame.world_pose(snake, *g, b);
    }
    let xi: Vec<[f64; 3]> = (0..tr.len())
        .map(|k| {
            let x = xi_head.get(k).copied().unwrap_or([0.0; 3]);
            frame.body_velocity(snake, &tr.b_rad[k], &tr.b_rate[k], x)
        })
        .collect();
    let mut zeta = Vec::with_capacity(tr.len());
    let mut acc = [0.0; 3];
    for k in 0..tr.len() {
        if k > 0 {
            let dt = tr.t_secs[k] - tr.t_secs[k - 1];
            for (i, a) in acc.iter_mut().enumerate() {
                *a += 0.5 * dt * (xi[k][i] + xi[k - 1][i]);
            }
        }
        zeta.push(acc);
    }
    (out, zeta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints() {
        assert_eq!("link:1".parse::<BodyFrame>(), Ok(BodyFrame::Head));
        assert_eq!("LINK:3".parse::<BodyFrame>(), Ok(BodyFrame::Link(3)));
        assert_eq!(" com ".parse::<BodyFrame>(), Ok(BodyFrame::Com));
        for bad in ["link:0", "link", "link:x", "tail", ""] {
            assert!(bad.parse::<BodyFrame>().is_err(), "{bad}");
        }
        assert_eq!(BodyFrame::Link(4).to_string(), "link:4");
        let snake = Snake::new(4, 1.0).unwrap();
        assert!(BodyFrame::Link(5).check(&snake).is_err());
        assert!(BodyFrame::Link(4).check(&snake).is_ok());
    }

    /// The conjugated displacement equals the frame's own relative pose
    /// for a motion that returns the shape.
    #[test]
    fn conjugate_is_the_frame_displacement() {
        let snake = Snake::new(5, 0.7).unwrap();
        let b = [0.3, -0.5, 0.8, 0.1];
        let (g0, g1) = ([0.2, -0.1, 0.4], [1.3, 0.6, 1.1]);
        for f in [BodyFrame::Head, BodyFrame::Link(3), BodyFrame::Com] {
            let direct = relative(f.world_pose(&snake, g0, &b), f.world_pose(&snake, g1, &b));
            let conj = f.conjugate(&snake, &b, relative(g0, g1));
            for i in 0..3 {
                assert!(
                    (direct[i] - conj[i]).abs() < 1e-12,
                    "{f}: {direct:?} {conj:?}"
                );
            }
        }
    }

    /// The body velocity of a frame against a finite difference of its
    /// world pose along a made-up motion.
    #[test]
    fn body_velocity_matches_pose_derivative() {
        let snake = Snake::new(4, 1.0).unwrap();
        let g = |t: f64| [0.3 * t, 0.1 * t * t, 0.5 * t];
        let b = |t: f64| vec![0.4 * t.sin(), -0.2 + 0.3 * t, 0.5 * t.cos()];
        let t = 0.7;
        let h = 1e-6;
        // Central differences in the frame at t itself.
        let velocity = |pose: &dyn Fn(f64) -> [f64; 3]| {
            let (p, m) = (
                relative(pose(t), pose(t + h)),
                relative(pose(t), pose(t - h)),
            );
            [0, 1, 2].map(|i| (p[i] - m[i]) / (2.0 * h))
        };
        let xi_head = velocity(&g);
        let rate: Vec<f64> = b(t + h)
            .iter()
            .zip(b(t - h))
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect();
        for f in [BodyFrame::Link(2), BodyFrame::Link(4), BodyFrame::Com] {
            let pose = |t: f64| f.world_pose(&snake, g(t), &b(t));
            let fd = velocity(&pose);
            let xi = f.body_velocity(&snake, &b(t), &rate, xi_head);
            for i in 0..3 {
                assert!((fd[i] - xi[i]).abs() < 1e-6, "{f}: {fd:?} vs {xi:?}");
            }
        }
    }
}
