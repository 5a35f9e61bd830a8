//! Robot snapshots from the model: a [`Snake`] at joint angles and a world
//! pose becomes a [`RobotSnapshot`] of link poses (Figs 1, 8, 24).

use crate::figure::{Layer, RobotSnapshot};
use crate::model::Snake;

/// World (x, y, θ) of every link centre: [`Snake::link_poses_body`] at
/// `angles_rad` (radians) composed with `pose_world`, the world pose of
/// link 1's centre.
#[must_use]
fn link_poses_world(snake: Snake, angles_rad: &[f64], pose_world: [f64; 3]) -> Vec<[f64; 3]> {
    let [x0, y0, th0] = pose_world;
    let (s, c) = th0.sin_cos();
    snake
        .link_poses_body(angles_rad)
        .into_iter()
        .map(|[x, y, th]| [x0 + c * x - s * y, y0 + s * x + c * y, th0 + th])
        .collect()
}

/// The snapshot of `snake` at joint angles α_1..α_{m−1} (radians) with
/// link 1's centre at world pose `pose_world` (x, y, θ); no joint
/// highlighted, no fade.
#[must_use]
pub fn snapshot(snake: Snake, angles_rad: &[f64], pose_world: [f64; 3]) -> RobotSnapshot {
    RobotSnapshot::new(
        link_poses_world(snake, angles_rad, pose_world),
        snake.link_length(),
    )
}

/// Snapshots along a path, the oldest most faded (Figs 8, 24): `poses[k]`
/// and `angles[k]` for each, fading from `max_fade` to 0.
#[must_use]
pub fn robot_row(
    snake: Snake,
    poses_world: &[[f64; 3]],
    angles_rad: &[Vec<f64>],
    commanded: &[usize],
    max_fade: f32,
) -> Vec<Layer> {
    let n = poses_world.len().min(angles_rad.len());
    (0..n)
        .map(|k| {
            let fade = if n > 1 {
                max_fade * (1.0 - k as f32 / (n - 1) as f32)
            } else {
                0.0
            };
            Layer::Robot(
                snapshot(snake, &angles_rad[k], poses_world[k])
                    .commanded(commanded.to_vec())
                    .fade(fade),
            )
        })
        .collect()
}
