//! Closed forms of Dear et al., IJRR 2020 (eqs 9, 12, 13): test oracles for
//! the general constraint solve in `model::kinematics`, which stays the
//! source of truth.

/// Body connection of the 3-link robot, eq 9: ξ = −A (α̇_1, α̇_2) with rows
/// (x, y, θ) and columns (α_1, α_2). `None` on the singular line α_1 = α_2
/// (D = 0).
#[must_use]
pub fn three_link_neg_a(link_length: f64, a1: f64, a2: f64) -> Option<[[f64; 2]; 3]> {
    let r = link_length;
    let d = 2.0 / r * (-a1.sin() - (a1 - a2).sin() + a2.sin());
    if d == 0.0 {
        return None;
    }
    Some([
        [(a1.cos() + (a1 - a2).cos()) / d, (1.0 + a1.cos()) / d],
        [0.0, 0.0],
        [
            2.0 / r * (a1.sin() + (a1 - a2).sin()) / d,
            2.0 / r * a1.sin() / d,
        ],
    ])
}

/// Passive joint α_{i+2} after two adjacent commanded joints α_i, α_{i+1},
/// eq 12: α̇_{i+2} = J (α̇_i, α̇_{i+1}). The same expression holds for
/// α_{i−1} by symmetry of the chain.
#[must_use]
pub fn passive_after_adjacent(ai: f64, ai1: f64, ai2: f64) -> [f64; 2] {
    let pre = (0.5 * ai2).cos() / (0.5 * (ai - ai1)).sin();
    [
        pre * (0.5 * (ai1 - ai2)).sin() / (0.5 * ai).cos(),
        -pre * (0.5 * (ai - 2.0 * ai1 + ai2)).sin() / (0.5 * ai1).cos(),
    ]
}

/// Passive joint α_i between two commanded joints α_{i−1}, α_{i+1}, eq 13:
/// α̇_i = J (α̇_{i−1}, α̇_{i+1}). Singular where α_i = ½(α_{i−1} + α_{i+1}).
#[must_use]
pub fn passive_between(a_prev: f64, ai: f64, a_next: f64) -> [f64; 2] {
    let pre = (0.5 * ai).cos() / (0.5 * (a_prev - 2.0 * ai + a_next)).sin();
    [
        pre * (0.5 * (ai - a_next)).sin() / (0.5 * a_prev).cos(),
        pre * (0.5 * (ai - a_prev)).sin() / (0.5 * a_next).cos(),
    ]
}
