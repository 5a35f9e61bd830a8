//! A planar N-link snake on anisotropic viscous ground friction under
//! lateral undulation, after Liljebäck et al. (ref \[5\] of the supplement),
//! used to test δ_opt(N) in a physical simulation.
//!
//! Links 1..N of length L and mass m (inertia mL²/12 about the centre);
//! joint angles are prescribed, φ_i(t) = α sin(ωt + (i−1)δ), i = 1..N−1
//! (the joint torques are whatever realises them). Each link touches the
//! ground at its centre — where the wheeled snake has its wheel — and feels
//! the viscous force f_k = −(c_t (t̂_k·v_k) t̂_k + c_n (n̂_k·v_k) n̂_k), t̂_k
//! along the link, n̂_k normal to it. The unknowns are the pose
//! g = (x, y, θ) of link 1's centre in the world (the project's body frame).
//!
//! With G_k = [I₂ | J d_k] (d_k = link k's centre minus link 1's, J the
//! quarter turn), the link velocities are v_k = G_k ġ + R ṙ_k and Newton–Euler
//! for the whole chain (joint forces and torques are internal) is
//!   (Σ G_kᵀ m G_k + diag(0, 0, N·mL²/12)) g̈
//!       = Σ G_kᵀ (f_k − m a_k⁰) − (0, 0, Σ mL²/12 · β̈_k),
//! a_k⁰ the part of link k's acceleration not linear in g̈. With m = 0 this
//! becomes the quasi-static (resistive-force) balance Σ G_kᵀ f_k = 0, linear
//! in ġ; as c_n/c_t → ∞ its solution tends to the no-slip solution, the
//! wheeled snake's connection ξ = −A ḃ of eq 4.

// Small fixed-size matrix algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::delta_opt;
use super::{within, SerpentineError};
use crate::numerics::rk4;
use crate::numerics::roots::golden_section_max;

/// Most links simulated.
pub const MAX_FRICTION_LINKS: usize = 64;

/// The robot and its ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionSnake {
    links: usize,
    /// Link length L, m.
    pub link_length_m: f64,
    /// Link mass m, kg; 0 selects the quasi-static model.
    pub mass_kg: f64,
    /// Tangential viscous coefficient c_t, N·s/m per link.
    pub c_t: f64,
    /// Normal viscous coefficient c_n, N·s/m per link.
    pub c_n: f64,
}

/// Lateral undulation φ_i(t) = α sin(ωt + (i−1)δ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Undulation {
    /// Amplitude α, rad.
    pub alpha_rad: f64,
    /// Frequency ω, rad/s.
    pub omega_rad_s: f64,
    /// Phase offset between neighbouring joints δ, rad.
    pub delta_rad: f64,
}

impl Undulation {
    /// Joint angles, rates and accelerations at t (each N − 1 long).
    pub fn joints(&self, t_secs: f64, b: &mut [f64], bd: &mut [f64], bdd: &mut [f64]) {
        let (a, w) = (self.alpha_rad, self.omega_rad_s);
        for i in 0..b.len() {
            let (s, c) = (w * t_secs + i as f64 * self.delta_rad).sin_cos();
            b[i] = a * s;
            bd[i] = a * w * c;
            bdd[i] = -a * w * w * s;
        }
    }

    /// The period 2π/ω, s.
    #[must_use]
    pub fn period_secs(&self) -> f64 {
        std::f64::consts::TAU / self.omega_rad_s
    }
}

/// Position, velocity and acceleration of a link centre in the body frame
/// of link 1, and the link's body-frame angle with its derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkMotion {
    /// Centre r_k, m.
    pub r: [f64; 2],
    /// ṙ_k, m/s.
    pub rd: [f64; 2],
    /// r̈_k, m/s².
    pub rdd: [f64; 2],
    /// β_k = α_1 + … + α_{k−1}, rad.
    pub beta: f64,
    /// β̇_k, rad/s.
    pub betad: f64,
    /// β̈_k, rad/s².
    pub betadd: f64,
}

/// The chain of eq 2 in the body frame of link 1 with first and second time
/// derivatives: r_{k+1} = r_k + (L/2)(u(β_k) + u(β_{k+1})).
#[must_use]
pub(crate) fn body_chain(
    link_length_m: f64,
    b: &[f64],
    bd: &[f64],
    bdd: &[f64],
) -> Vec<LinkMotion> {
    let h = 0.5 * link_length_m;
    let mut out = Vec::with_capacity(b.len() + 1);
    let mut cur = LinkMotion::default();
    out.push(cur);
    // u, u̇ = β̇ J u, ü = β̈ J u − β̇² u, with u = (cos β, sin β).
    let du = |m: &LinkMotion| {
        let (s, c) = m.beta.sin_cos();
        let u = [c, s];
        let ju = [-s, c];
        let ud = [m.betad * ju[0], m.betad * ju[1]];
        let udd = [
            m.betadd * ju[0] - m.betad * m.betad * u[0],
            m.betadd * ju[1] - m.betad * m.betad * u[1],
        ];
        (u, ud, udd)
    };
    for l in 0..b.len() {
        let (u0, ud0, udd0) = du(&cur);
        let mut next = LinkMotion {
            beta: cur.beta + b[l],
            betad: cur.betad + bd[l],
            betadd: cur.betadd + bdd[l],
            ..LinkMotion::default()
        };
        let (u1, ud1, udd1) = du(&next);
        for c in 0..2 {
            next.r[c] = cur.r[c] + h * (u0[c] + u1[c]);
            next.rd[c] = cur.rd[c] + h * (ud0[c] + ud1[c]);
            next.rdd[c] = cur.rdd[c] + h * (udd0[c] + udd1[c]);
        }
        out.push(next);
        cur = next;
    }
    out
}

/// Per-link world quantities at one instant.
struct Contact {
    /// d_k = R r_k.
    d: [f64; 2],
    /// The part of v_k not from ġ: R ṙ_k.
    v_shape: [f64; 2],
    /// Tangent t̂_k.
    t: [f64; 2],
}

fn rot(th: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = th.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

impl FrictionSnake {
    /// A checked robot: 3..=64 links, link length in [1e-6, 1e3] m, friction
    /// coefficients in [1e-9, 1e9], mass zero (quasi-static) or in
    /// [1e-9, 1e6] kg.
    ///
    /// # Errors
    /// [`SerpentineError`] naming the first bad value.
    pub fn new(
        links: usize,
        link_length_m: f64,
        mass_kg: f64,
        c_t: f64,
        c_n: f64,
    ) -> Result<Self, SerpentineError> {
        if links < 3 {
            return Err(SerpentineError::TooFewLinks {
                what: "the friction snake",
                min: 3,
                got: links,
            });
        }
        if links > MAX_FRICTION_LINKS {
            return Err(SerpentineError::TooManyLinks {
                what: "the friction snake",
                max: MAX_FRICTION_LINKS,
                got: links,
            });
        }
        if mass_kg != 0.0 {
            within("mass", mass_kg, 1e-9, 1e6)?;
        }
        Ok(Self {
            links,
            link_length_m: within("link length", link_length_m, 1e-6, 1e3)?,
            mass_kg,
            c_t: within("c_t", c_t, 1e-9, 1e9)?,
            c_n: within("c_n", c_n, 1e-9, 1e9)?,
        })
    }

    /// Number of links N.
    #[must_use]
    pub fn links(&self) -> usize {
        self.links
    }

    /// Whether the quasi-static (massless) model is used.
    #[must_use]
    pub(crate) fn quasi_static(&self) -> bool {
        self.mass_kg == 0.0
    }

    /// State dimension: 3 (g) quasi-static, 6 (g, ġ) with inertia.
    #[must_use]
    pub(crate) fn state_dim(&self) -> usize {
        if self.quasi_static() {
            3
        } else {
            6
        }
    }

    fn contacts(&self, theta: f64, chain: &[LinkMotion]) -> Vec<Contact> {
        chain
            .iter()
            .map(|m| {
                let (s, c) = (theta + m.beta).sin_cos();
                Contact {
                    d: rot(theta, m.r),
                    v_shape: rot(theta, m.rd),
                    t: [c, s],
                }
            })
            .collect()
    }

    /// K_k = c_t t̂t̂ᵀ + c_n n̂n̂ᵀ.
    fn k_matrix(&self, t: [f64; 2]) -> [[f64; 2]; 2] {
        let n = [-t[1], t[0]];
        let mut k = [[0.0; 2]; 2];
        for (i, row) in k.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.c_t * t[i] * t[j] + self.c_n * n[i] * n[j];
            }
        }
        k
    }

    /// Σ G_kᵀ K_k G_k and Σ G_kᵀ K_k R ṙ_k: the friction wrench is
    /// −(first · ġ + second).
    fn friction_terms(&self, contacts: &[Contact]) -> (Matrix3<f64>, Vector3<f64>) {
        let mut kk = Matrix3::zeros();
        let mut kv = Vector3::zeros();
        for c in contacts {
            let k = self.k_matrix(c.t);
            let g = [[1.0, 0.0, -c.d[1]], [0.0, 1.0, c.d[0]]];
            for i in 0..3 {
                for j in 0..3 {
                    let mut s = 0.0;
                    for a in 0..2 {
                        for b in 0..2 {
                            s += g[a][i] * k[a][b] * g[b][j];
                        }
                    }
                    kk[(i, j)] += s;
                }
                let mut s = 0.0;
                for a in 0..2 {
                    for b in 0..2 {
                        s += g[a][i] * k[a][b] * c.v_shape[b];
                    }
                }
                kv[i] += s;
            }
        }
        (kk, kv)
    }

    /// Quasi-static world velocity ġ = (ẋ, ẏ, θ̇) of link 1 at heading θ.
    #[must_use]
    pub(crate) fn quasi_static_velocity(&self, theta: f64, chain: &[LinkMotion]) -> [f64; 3] {
        let contacts = self.contacts(theta, chain);
        let (kk, kv) = self.friction_terms(&contacts);
        // Σ GᵀKG is positive definite for c_t, c_n > 0 and N ≥ 2.
        let w = kk.lu().solve(&(-kv)).unwrap_or_else(Vector3::zeros);
        [w[0], w[1], w[2]]
    }

    /// Body velocity ξ = (ξ_x, ξ_y, ξ_θ) of link 1 in its own frame for the
    /// quasi-static model at joint angles `b` and rates `bd`.
    #[must_use]
    #[cfg(test)]
    pub(crate) fn quasi_static_xi(&self, b: &[f64], bd: &[f64]) -> [f64; 3] {
        let zeros = vec![0.0; b.len()];
        let chain = body_chain(self.link_length_m, b, bd, &zeros);
        self.quasi_static_velocity(0.0, &chain)
    }

    /// Right side of the ODE in the integrator's shape: y = g (quasi-static)
    /// or y = (g, ġ).
    pub(crate) fn rhs(&self, gait: &Undulation, t_secs: f64, y: &[f64], dy: &mut [f64]) {
        let nj = self.links - 1;
        let (mut b, mut bd, mut bdd) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
        gait.joints(t_secs, &mut b, &mut bd, &mut bdd);
        let chain = body_chain(self.link_length_m, &b, &bd, &bdd);
        let theta = y[2];
        if self.quasi_static() {
            let w = self.quasi_static_velocity(theta, &chain);
            dy[..3].copy_from_slice(&w);
            return;
        }
        let (m, l) = (self.mass_kg, self.link_length_m);
        let j_rot = m * l * l / 12.0;
        let gd = Vector3::new(y[3], y[4], y[5]);
        let contacts = self.contacts(theta, &chain);
        let (kk, kv) = self.friction_terms(&contacts);
        let mut rhs = -(kk * gd + kv);
        let mut mass = Matrix3::zeros();
        let th_d = gd[2];
        for (c, mo) in contacts.iter().zip(&chain) {
            let g = [[1.0, 0.0, -c.d[1]], [0.0, 1.0, c.d[0]]];
            // a⁰ = −θ̇² d + 2θ̇ J R ṙ + R r̈.
            let rrd = c.v_shape;
            let rrdd = rot(theta, mo.rdd);
            let a0 = [
                -th_d * th_d * c.d[0] - 2.0 * th_d * rrd[1] + rrdd[0],
                -th_d * th_d * c.d[1] + 2.0 * th_d * rrd[0] + rrdd[1],
            ];
            for i in 0..3 {
                rhs[i] -= m * (g[0][i] * a0[0] + g[1][i] * a0[1]);
                for j in 0..3 {
                    mass[(i, j)] += m * (g[0][i] * g[0][j] + g[1][i] * g[1][j]);
                }
            }
            rhs[2] -= j_rot * mo.betadd;
            mass[(2, 2)] += j_rot;
        }
        let acc = mass.lu().solve(&rhs).unwrap_or_else(Vector3::zeros);
        dy[..3].copy_from_slice(&[y[3], y[4], y[5]]);
        dy[3..6].copy_from_slice(&[acc[0], acc[1], acc[2]]);
    }

    /// RK4 steps per period: at least `min_steps`, and with inertia enough
    /// to keep dt below m/c_max (RK4 is stable to dt·rate ≈ 2.8; the
    /// friction rate of a link is c/m).
    #[must_use]
    pub(crate) fn steps_per_period(&self, gait: &Undulation, min_steps: usize) -> usize {
        if self.quasi_static() {
            return min_steps.max(8);
        }
        let rate = self.c_t.max(self.c_n) / self.mass_kg;
        // Saturates (to usize::MAX) rather than wraps for extreme ratios.
        let need = (gait.period_secs() * rate).ceil() as usize;
        min_steps.max(need).max(8)
    }

    /// Centre of mass of the links (equal masses) in the world, m.
    #[must_use]
    pub(crate) fn centre_of_mass(&self, gait: &Undulation, t_secs: f64, g: &[f64]) -> [f64; 2] {
        let nj = self.links - 1;
        let (mut b, mut bd, mut bdd) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
        gait.joints(t_secs, &mut b, &mut bd, &mut bdd);
        let chain = body_chain(self.link_length_m, &b, &bd, &bdd);
        let n = chain.len() as f64;
        let mut c = [0.0; 2];
        for mo in &chain {
            let d = rot(g[2], mo.r);
            c[0] += (g[0] + d[0]) / n;
            c[1] += (g[1] + d[1]) / n;
        }
        c
    }

    /// Average speed of the centre of mass, m/s: its displacement over
    /// `measure_periods` whole periods after `settle_periods` periods from
    /// rest at g = 0, divided by the time.
    #[must_use]
    pub(crate) fn average_speed(
        &self,
        gait: &Undulation,
        settle_periods: usize,
        measure_periods: usize,
        min_steps_per_period: usize,
    ) -> f64 {
        let spp = self.steps_per_period(gait, min_steps_per_period);
        let period = gait.period_secs();
        let dt = period / spp as f64;
        let mut y = vec![0.0; self.state_dim()];
        let mut w = rk4::Rk4Work::new(y.len());
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| self.rhs(gait, t, y, dy);
        let mut t = 0.0;
        let mut start = [0.0; 2];
        let total = settle_periods.saturating_add(measure_periods);
        for p in 0..total {
            if p == settle_periods {
                start = self.centre_of_mass(gait, t, &y);
            }
            for s in 0..spp {
                rk4::rk4_step(&mut f, t, &mut y, dt, &mut w);
                t = (p as f64 * spp as f64 + (s + 1) as f64) * dt;
            }
        }
        let end = self.centre_of_mass(gait, t, &y);
        (end[0] - start[0]).hypot(end[1] - start[1]) / (measure_periods as f64 * period)
    }

    /// Lateral slip of the wheels (contacts): RMS of n̂_k·v_k over RMS of
    /// |v_k|, over the links, for the quasi-static body velocity at `b`,
    /// `bd`. Zero for the wheeled snake.
    #[must_use]
    #[cfg(test)]
    pub(crate) fn lateral_slip_ratio(&self, b: &[f64], bd: &[f64]) -> f64 {
        let zeros = vec![0.0; b.len()];
        let chain = body_chain(self.link_length_m, b, bd, &zeros);
        let w = self.quasi_static_velocity(0.0, &chain);
        let (mut lat, mut all) = (0.0, 0.0);
        for c in self.contacts(0.0, &chain) {
            let v = [
                w[0] - w[2] * c.d[1] + c.v_shape[0],
                w[1] + w[2] * c.d[0] + c.v_shape[1],
            ];
            let vn = -c.t[1] * v[0] + c.t[0] * v[1];
            lat += vn * vn;
            all += v[0] * v[0] + v[1] * v[1];
        }
        if all > 0.0 {
            (lat / all).sqrt()
        } else {
            0.0
        }
    }
}

/// Settings of a δ sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepSettings {
    /// Grid points in (0, π), excluding the ends.
    pub grid: usize,
    /// Periods simulated before measuring.
    pub settle_periods: usize,
    /// Periods measured.
    pub measure_periods: usize,
    /// Minimum RK4 steps per period.
    pub steps_per_period: usize,
    /// Golden-section refinement tolerance on δ, rad (0 = grid only).
    pub refine_tol_rad: f64,
}

/// The δ of the grid point k (1-based) of `grid` interior points of (0, π).
#[must_use]
pub(crate) fn grid_delta(k: usize, grid: usize) -> f64 {
    std::f64::consts::PI * k as f64 / (grid + 1) as f64
}

/// Checks α finite and non-zero, ω positive.
///
/// # Errors
/// [`SerpentineError`].
pub fn check_gait(alpha_rad: f64, omega_rad_s: f64) -> Result<(), SerpentineError> {
    let a = within(
        "alpha",
        alpha_rad,
        -std::f64::consts::PI,
        std::f64::consts::PI,
    )?;
    if a == 0.0 {
        return Err(SerpentineError::OutOfRange {
            name: "alpha",
            need: "non-zero",
            value: a,
        });
    }
    within("omega", omega_rad_s, 1e-6, 1e6)?;
    Ok(())
}

/// The most link-steps (RK4 steps times links, the cost of a step growing
/// with N) one friction sweep takes over all N, grid points and periods:
/// about 15 times the default sweep, minutes at most.
pub const MAX_SWEEP_STEPS: f64 = 2e8;

/// The most RK4 steps per drive period (stiff friction over a small mass).
pub const MAX_STEPS_PER_PERIOD: usize = 1_000_000;

/// Checks the work of a sweep before it starts: periods without overflow,
/// steps per period and the total link-steps (grid and refinement) bounded.
fn check_sweep_work(
    snakes: &[FrictionSnake],
    gait: &Undulation,
    st: SweepSettings,
) -> Result<(), SerpentineError> {
    let periods = st.settle_periods as f64 + st.measure_periods as f64;
    // Golden-section evaluations: the bracket of two grid cells shrinks by
    // 0.618 per iteration down to the tolerance, at most 200 iterations.
    let bracket = 2.0 * std::f64::consts::PI / (st.grid as f64 + 1.0);
    let refine = if st.refine_tol_rad > 0.0 {
        ((bracket / st.refine_tol_rad).ln() / 1.618_f64.ln()).clamp(0.0, 200.0) + 2.0
    } else {
        0.0
    };
    let mut steps = 0.0;
    for s in snakes {
        let spp = s.steps_per_period(gait, st.steps_per_period);
        if spp > MAX_STEPS_PER_PERIOD {
            return Err(SerpentineError::TooMuchWork {
                what: "RK4 steps per period (friction over mass)",
                amount: spp as f64,
                limit: MAX_STEPS_PER_PERIOD as f64,
            });
        }
        steps += (st.grid as f64 + refine) * periods * spp as f64 * s.links() as f64;
    }
    if steps > MAX_SWEEP_STEPS {
        return Err(SerpentineError::TooMuchWork {
            what: "link-steps (RK4 steps times links) of the sweep",
            amount: steps,
            limit: MAX_SWEEP_STEPS,
        });
    }
    Ok(())
}

/// Golden-section refinement of the speed maximum around grid point `k`
/// (the bracket is the two neighbours), to `tol` in δ. Returns (δ, speed).
///
/// # Errors
/// [`SerpentineError::Numerics`] when the bracket does not shrink to
/// `tol` within 200 iterations (a `tol` below rounding).
pub(crate) fn refine_maximum(
    speed: impl Fn(f64) -> f64,
    k: usize,
    grid: usize,
    tol: f64,
) -> Result<(f64, f64), SerpentineError> {
    let a = grid_delta(k.saturating_sub(1), grid).max(1e-6);
    let b = grid_delta(k + 1, grid).min(std::f64::consts::PI - 1e-6);
    Ok(golden_section_max(
        speed,
        a,
        b,
        tol,
        200,
        "the speed maximum",
    )?)
}

/// Every simulated grid point of a friction sweep: (N, δ rad, speed m/s).
pub type SweepGrid = Vec<(usize, f64, f64)>;

/// One optimum of the friction sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionOptimum {
    /// N.
    pub links: usize,
    /// Speed-maximising δ in the simulation, rad.
    pub delta_sim: f64,
    /// δ_opt(N) of eq 2, rad.
    pub delta_opt: f64,
    /// Largest speed, m/s.
    pub speed_max: f64,
    /// Speed at δ_opt, m/s.
    pub speed_at_delta_opt: f64,
}

/// Sweeps δ over the grid for every N in `lo..=hi` (length, mass and
/// friction taken from `ground`), in parallel over (N, δ) with rayon, then
/// refines each N's best grid point by golden section. `tick` is called
/// once per finished grid simulation and once per finished refinement
/// ((hi − lo + 1)(grid + 1) calls in all). Returns the grid and the optima.
/// Plain data for the friction-sweep figure (δ_sim and δ_opt against N,
/// speed against δ per N).
///
/// # Errors
/// Bad N (as [`FrictionSnake::new`]) or gait ([`check_gait`]).
pub fn sweep(
    lo: usize,
    hi: usize,
    ground: &FrictionSnake,
    alpha_rad: f64,
    omega_rad_s: f64,
    st: SweepSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<(SweepGrid, Vec<FrictionOptimum>), SerpentineError> {
    check_gait(alpha_rad, omega_rad_s)?;
    let snakes: Vec<FrictionSnake> = (lo..=hi)
        .map(|n| {
            FrictionSnake::new(
                n,
                ground.link_length_m,
                ground.mass_kg,
                ground.c_t,
                ground.c_n,
            )
        })
        .collect::<Result<_, _>>()?;
    check_sweep_work(
        &snakes,
        &Undulation {
            alpha_rad,
            omega_rad_s,
            delta_rad: 1.0,
        },
        st,
    )?;
    let speed = |snake: &FrictionSnake, delta: f64| {
        let gait = Undulation {
            alpha_rad,
            omega_rad_s,
            delta_rad: delta,
        };
        snake.average_speed(
            &gait,
            st.settle_periods,
            st.measure_periods,
            st.steps_per_period,
        )
    };
    let jobs: Vec<(usize, usize)> = (0..snakes.len())
        .flat_map(|i| (1..=st.grid).map(move |k| (i, k)))
        .collect();
    let grid: SweepGrid = jobs
        .par_iter()
        .map(|&(i, k)| {
            let d = grid_delta(k, st.grid);
            let v = speed(&snakes[i], d);
            tick();
            (snakes[i].links(), d, v)
        })
        .collect();
    let optima = snakes
        .par_iter()
        .enumerate()
        .map(|(i, snake)| {
            let row = &grid[i * st.grid..(i + 1) * st.grid];
            let (kbest, _) = row
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |acc, (k, r)| {
                    if r.2 > acc.1 {
                        (k, r.2)
                    } else {
                        acc
                    }
                });
            let (delta_sim, speed_max) = if st.refine_tol_rad > 0.0 {
                refine_maximum(|d| speed(snake, d), kbest + 1, st.grid, st.refine_tol_rad)?
            } else {
                (row[kbest].1, row[kbest].2)
            };
            let d_opt = delta_opt::delta_opt(snake.links())?;
            let at_opt = speed(snake, d_opt);
            tick();
            Ok(FrictionOptimum {
                links: snake.links(),
                delta_sim,
                delta_opt: d_opt,
                speed_max,
                speed_at_delta_opt: at_opt,
            })
        })
        .collect::<Result<Vec<_>, SerpentineError>>()?;
    Ok((grid, optima))
}

/// The wheeled-snake limit, the quasi-static limit and δ_opt in simulation.
#[cfg(test)]
mod limits {
    use super::*;
    use crate::model::{Commanded, Snake};
    use crate::serpentine::delta_opt::delta_opt;

    /// Positions of the chain are the model's `link_poses_body`; its velocities
    /// and accelerations are the time derivatives of its positions (central
    /// differences, h = 1e-5 s: truncation ~1e-10, rounding ~1e-11).
    #[test]
    fn body_chain_matches_model_and_differences() {
        let gait = Undulation {
            alpha_rad: 0.6,
            omega_rad_s: 1.3,
            delta_rad: 0.8,
        };
        let snake = Snake::new(6, 0.3).unwrap();
        let at = |t: f64| {
            let (mut b, mut bd, mut bdd) = (vec![0.0; 5], vec![0.0; 5], vec![0.0; 5]);
            gait.joints(t, &mut b, &mut bd, &mut bdd);
            (b.clone(), body_chain(0.3, &b, &bd, &bdd))
        };
        let (t, h) = (0.7, 1e-5);
        let (b, chain) = at(t);
        let poses = snake.link_poses_body(&b);
        let (_, before) = at(t - h);
        let (_, after) = at(t + h);
        for k in 0..6 {
            for c in 0..2 {
                assert!((chain[k].r[c] - poses[k][c]).abs() < 1e-14);
                let fd = (after[k].r[c] - before[k].r[c]) / (2.0 * h);
                assert!((chain[k].rd[c] - fd).abs() < 1e-8, "link {k}");
                let fdd = (after[k].rd[c] - before[k].rd[c]) / (2.0 * h);
                assert!((chain[k].rdd[c] - fdd).abs() < 1e-8, "link {k}");
            }
            assert!((chain[k].beta - poses[k][2]).abs() < 1e-14);
        }
    }

    /// As c_n/c_t grows, the quasi-static friction snake's body velocity tends
    /// to the wheeled snake's ξ = −A ḃ from the general constraint solve
    /// (`Snake::connection`, eq 4) for N = 3, and the lateral slip of the
    /// contacts tends to 0, both like c_t/c_n once c_n/c_t ≳ 100. Configurations with a
    /// normalised det below 0.05 (near the singular line α₁ = α₂) are skipped.
    #[test]
    fn large_normal_friction_gives_the_wheeled_snake() {
        let l = 0.14;
        let wheeled = Snake::new(3, l).unwrap();
        let cmd = Commanded::new(&wheeled, 1, 2).unwrap();
        let mut errs = Vec::new();
        let mut slips = Vec::new();
        for ratio in [10.0, 100.0, 1000.0, 10_000.0, 100_000.0] {
            let fs = FrictionSnake::new(3, l, 0.0, 1.0, ratio).unwrap();
            let (mut worst, mut worst_slip, mut used) = (0.0f64, 0.0f64, 0);
            for i in 0..9 {
                for j in 0..9 {
                    let b = [-1.0 + 0.25 * i as f64, -0.9 + 0.25 * j as f64];
                    let bd = [0.4 - 0.1 * j as f64, -0.3 + 0.07 * i as f64];
                    let Ok(conn) = wheeled.connection(cmd, &b) else {
                        continue;
                    };
                    if conn.det_normalized.abs() < 0.05 {
                        continue;
                    }
                    used += 1;
                    let want: Vec<f64> = (0..3)
                        .map(|r| conn.neg_a[r][0] * bd[0] + conn.neg_a[r][1] * bd[1])
                        .collect();
                    let got = fs.quasi_static_xi(&b, &bd);
                    // Compare (ξ_x, ξ_y, L·ξ_θ), all in m/s.
                    let scale = [1.0, 1.0, l];
                    let diff: f64 = (0..3)
                        .map(|r| ((got[r] - want[r]) * scale[r]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    let norm: f64 = (0..3)
                        .map(|r| (want[r] * scale[r]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                        .max(1e-3 * l);
                    worst = worst.max(diff / norm);
                    worst_slip = worst_slip.max(fs.lateral_slip_ratio(&b, &bd));
                }
            }
            assert!(used > 40, "only {used} configurations");
            errs.push(worst);
            slips.push(worst_slip);
        }
        // Measured: errors 0.91, 0.50, 0.091, 0.010, 0.0010; slips 0.72, 0.11,
        // 0.011, 0.0011, 0.00011. Monotone throughout; from c_n/c_t = 100 on
        // (the asymptotic regime; nearer the singular line it starts later)
        // each decade cuts both by about 10.
        for w in errs.windows(2).chain(slips.windows(2)) {
            assert!(w[1] < w[0], "errors {errs:?} slips {slips:?}");
        }
        for i in 2..5 {
            assert!(errs[i] < 0.2 * errs[i - 1], "errors {errs:?}");
            assert!(slips[i] < 0.2 * slips[i - 1], "slips {slips:?}");
        }
        assert!(errs[4] < 2e-3, "errors {errs:?}");
        assert!(slips[4] < 2e-4, "slips {slips:?}");
    }

    /// A light snake (m = 0.01 kg; friction time m/c_t = 0.01 s against a 6.3 s
    /// period) moves like the quasi-static one: speeds agree to 1 %.
    #[test]
    fn small_mass_approaches_quasi_static() {
        let gait = Undulation {
            alpha_rad: 0.5,
            omega_rad_s: 1.0,
            delta_rad: 1.2,
        };
        let qs = FrictionSnake::new(4, 0.14, 0.0, 1.0, 10.0).unwrap();
        let dy = FrictionSnake::new(4, 0.14, 0.01, 1.0, 10.0).unwrap();
        let v0 = qs.average_speed(&gait, 1, 2, 200);
        let v1 = dy.average_speed(&gait, 1, 2, 200);
        assert!(v0 > 0.0);
        assert!((v1 - v0).abs() < 0.01 * v0, "{v1} vs {v0}");
    }

    fn sim_optimum(links: usize, alpha: f64) -> f64 {
        let snake = FrictionSnake::new(links, 0.14, 0.0, 1.0, 10.0).unwrap();
        let speed = |d: f64| {
            let g = Undulation {
                alpha_rad: alpha,
                omega_rad_s: 1.0,
                delta_rad: d,
            };
            snake.average_speed(&g, 1, 1, 100)
        };
        let grid = 16;
        let (k, _) = (1..=grid)
            .map(|k| (k, speed(grid_delta(k, grid))))
            .fold((1, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        refine_maximum(speed, k, grid, 1e-3).unwrap().0
    }

    /// Liljebäck's δ_opt is a small-amplitude result: at α = 0.05 rad the
    /// simulated speed-maximising δ is within 1 % of δ_opt(N) (N = 3, 5);
    /// at α = 0.5 rad it lies clearly below it (more than 10 % for N = 5).
    #[test]
    fn small_amplitude_optimum_is_delta_opt() {
        for n in [3, 5] {
            let d = sim_optimum(n, 0.05);
            let want = delta_opt(n).unwrap();
            assert!((d - want).abs() < 0.01 * want, "N={n}: {d} vs {want}");
        }
        let d5 = sim_optimum(5, 0.5);
        let want = delta_opt(5).unwrap();
        assert!(d5 < 0.9 * want, "{d5} vs {want}");
    }

    /// The library sweep (the friction-sweep figure's data): one grid row per
    /// (N, δ) in order, one optimum per N, and one tick per simulation batch.
    #[test]
    fn sweep_returns_plain_data() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let ground = FrictionSnake::new(3, 0.14, 0.0, 1.0, 10.0).unwrap();
        let st = SweepSettings {
            grid: 8,
            settle_periods: 1,
            measure_periods: 1,
            steps_per_period: 60,
            refine_tol_rad: 1e-2,
        };
        let ticks = AtomicUsize::new(0);
        let (grid, optima) = sweep(3, 4, &ground, 0.3, 1.0, st, &|| {
            ticks.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(grid.len(), 16);
        assert_eq!(grid[0].0, 3);
        assert_eq!(grid[15].0, 4);
        assert!(grid.windows(2).take(7).all(|w| w[1].1 > w[0].1));
        assert_eq!(optima.len(), 2);
        assert_eq!(ticks.load(Ordering::Relaxed), 2 * 9);
        for o in &optima {
            assert!(o.speed_max >= o.speed_at_delta_opt * (1.0 - 1e-9));
            assert!(o.delta_sim > 0.0 && o.delta_sim < std::f64::consts::PI);
        }
        assert!(sweep(2, 4, &ground, 0.3, 1.0, st, &|| {}).is_err());
        assert!(sweep(3, 4, &ground, 0.0, 1.0, st, &|| {}).is_err());
    }
}
