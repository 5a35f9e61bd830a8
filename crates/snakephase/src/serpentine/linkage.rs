//! How well an N-link convex linkage fits a half-period of a sinusoid
//! (Sec. III): the area error ε_Area, the difference between the areas that
//! the sinusoid and the linkage enclose with the line joining their
//! endpoints.
//!
//! The half period is y = A sin(2πx/λ), x ∈ [0, λ/2], enclosing Aλ/π. Two
//! fits of N equal links:
//! - [`Fit::Inscribed`] — the supplement's setting: first and last joints on
//!   the sinusoid's endpoints, every joint on the curve, the linkage below
//!   it; the link length is solved for, so the total length N·L stays below
//!   the arc length S;
//! - [`Fit::Tangent`] — fixed total length S: link k points along the
//!   sinusoid's tangent at arc length (k − ½)S/N (the discrete serpenoid).

use super::{within, SerpentineError};
use crate::numerics::roots::{brent_root, newton_root};

/// A half-period sinusoid y = A sin(2πx/λ), x ∈ [0, λ/2].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Amplitude A (length unit of the caller).
    pub amplitude: f64,
    /// Wavelength λ (same unit).
    pub wavelength: f64,
}

/// How the linkage is fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    /// Joints on the curve, endpoints on its endpoints (Sec. III).
    Inscribed,
    /// Total length equal to the arc length, links along sampled tangents.
    Tangent,
}

impl Fit {
    /// Parses `inscribed` or `tangent`.
    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "inscribed" => Some(Self::Inscribed),
            "tangent" => Some(Self::Tangent),
            _ => None,
        }
    }
}

/// One fitted linkage.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkageFit {
    /// Number of links N.
    pub links: usize,
    /// Length of each link.
    pub link_length: f64,
    /// Joint positions (N + 1 points, first and last the endpoints).
    pub joints: Vec<[f64; 2]>,
    /// |area(sinusoid) − area(linkage)|, each with its endpoint chord.
    pub area_error: f64,
    /// area_error / (Aλ/π).
    pub relative_error: f64,
}

/// Nodes and weights of 8-point Gauss–Legendre on [−1, 1].
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// The most links summed over the link counts of one linkage run (each fit
/// of N links costs ~N root searches): a run of 2..=1000 fits.
pub const MAX_LINKS_SUMMED: usize = 500_000;

/// Checks that fitting every N in `lo..=hi` stays within
/// [`MAX_LINKS_SUMMED`].
///
/// # Errors
/// [`SerpentineError::TooMuchWork`].
pub fn check_links_work(lo: usize, hi: usize) -> Result<(), SerpentineError> {
    let sum = (lo as f64 + hi as f64) * (hi as f64 - lo as f64 + 1.0) / 2.0;
    if sum > MAX_LINKS_SUMMED as f64 {
        return Err(SerpentineError::TooMuchWork {
            what: "links summed over the fits (N = lo..=hi)",
            amount: sum,
            limit: MAX_LINKS_SUMMED as f64,
        });
    }
    Ok(())
}

impl Sinusoid {
    /// A checked sinusoid: A and λ in [1e-6, 1e6] (link lengths) and A/λ in
    /// [1e-2, 1e2], where the fits converge in bounded time.
    ///
    /// # Errors
    /// [`SerpentineError::OutsideRange`].
    pub fn new(amplitude: f64, wavelength: f64) -> Result<Self, SerpentineError> {
        let amplitude = within("amplitude", amplitude, 1e-6, 1e6)?;
        let wavelength = within("wavelength", wavelength, 1e-6, 1e6)?;
        within("amplitude / wavelength", amplitude / wavelength, 1e-2, 1e2)?;
        Ok(Self {
            amplitude,
            wavelength,
        })
    }

    fn k(&self) -> f64 {
        std::f64::consts::TAU / self.wavelength
    }

    /// The point at x.
    #[must_use]
    pub fn point(&self, x: f64) -> [f64; 2] {
        [x, self.amplitude * (self.k() * x).sin()]
    }

    /// Slope dy/dx at x.
    #[must_use]
    pub(crate) fn slope(&self, x: f64) -> f64 {
        self.amplitude * self.k() * (self.k() * x).cos()
    }

    /// Area between the half period and the x axis, Aλ/π.
    #[must_use]
    pub fn area(&self) -> f64 {
        self.amplitude * self.wavelength / std::f64::consts::PI
    }

    /// Arc length from 0 to x (composite 8-point Gauss–Legendre, 64 panels
    /// per half period; the integrand is analytic, so this is exact to
    /// rounding for the amplitudes a user types).
    #[must_use]
    pub fn arc_length(&self, x: f64) -> f64 {
        let panels = ((64.0 * 2.0 * x / self.wavelength).ceil() as usize).max(1);
        let h = x / panels as f64;
        let mut s = 0.0;
        for p in 0..panels {
            let mid = (p as f64 + 0.5) * h;
            for &(node, w) in &GL8 {
                for sign in [-1.0, 1.0] {
                    let xx = mid + sign * node * 0.5 * h;
                    s += w * 0.5 * h * (1.0 + self.slope(xx).powi(2)).sqrt();
                }
            }
        }
        s
    }

    /// The x with arc_length(x) = s (Newton from the chord guess, at most
    /// 50 steps, until a step is below 1e-15 λ).
    ///
    /// # Errors
    /// [`SerpentineError::Numerics`] when Newton does not converge.
    pub(crate) fn x_at_arc_length(&self, s: f64) -> Result<f64, SerpentineError> {
        let total = self.arc_length(0.5 * self.wavelength);
        let x0 = s / total * 0.5 * self.wavelength;
        let f_and_slope = |x: f64| (self.arc_length(x) - s, (1.0 + self.slope(x).powi(2)).sqrt());
        Ok(newton_root(
            f_and_slope,
            x0,
            1e-15 * self.wavelength,
            50,
            "the x at an arc length",
        )?)
    }
}

/// Area enclosed by a polyline and the segment joining its ends (shoelace),
/// positive for a curve above its chord traversed left to right.
#[must_use]
pub(crate) fn polygon_area_over_chord(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        s += a[0] * b[1] - b[0] * a[1];
    }
    -0.5 * s
}

/// Joints of the inscribed linkage with link length `l`: walk along the
/// curve from x = 0, each joint the first point at distance `l` from the
/// last (the sinusoid is continued past λ/2 when `l` is too long).
fn inscribed_walk(s: &Sinusoid, links: usize, l: f64) -> Result<Vec<[f64; 2]>, SerpentineError> {
    let mut joints = vec![s.point(0.0)];
    let mut x = 0.0;
    for _ in 0..links {
        let p = s.point(x);
        let dist = |xx: f64| {
            let q = s.point(xx);
            (q[0] - p[0]).hypot(q[1] - p[1]) - l
        };
        // |q − p| ≥ |xx − x|, so the distance passes l before xx = x + l
        // (the margin keeps rounding of x + l from closing the bracket).
        x = brent_root(
            dist,
            x,
            x + 1.001 * l,
            1e-15 * s.wavelength,
            "a linkage joint",
        )?;
        joints.push(s.point(x));
    }
    Ok(joints)
}

/// The fitted linkage of `links` links (N ≥ 2).
///
/// # Errors
/// [`SerpentineError::TooFewLinks`] for N < 2; [`SerpentineError::Numerics`]
/// if a root search fails (it does not for a convex half period).
pub fn fit(s: &Sinusoid, links: usize, how: Fit) -> Result<LinkageFit, SerpentineError> {
    if links < 2 {
        return Err(SerpentineError::TooFewLinks {
            what: "the linkage fit",
            min: 2,
            got: links,
        });
    }
    let half = 0.5 * s.wavelength;
    let total = s.arc_length(half);
    let n = links as f64;
    let (link_length, joints) = match how {
        Fit::Inscribed => {
            // The last joint's x grows with l: below λ/2 at l = λ/(2N) (each
            // chord spans at most l in x), beyond it at l = S/N (chords are
            // shorter than the arcs they cut).
            let end_x = |l: f64| {
                inscribed_walk(s, links, l)
                    .map(|j| j[links][0] - half)
                    .unwrap_or(f64::NAN)
            };
            let l = brent_root(end_x, half / n, total / n, 1e-15 * half, "the link length")?;
            let mut joints = inscribed_walk(s, links, l)?;
            joints[links] = s.point(half);
            (l, joints)
        }
        Fit::Tangent => {
            let l = total / n;
            let mut joints = vec![[0.0, 0.0]];
            let mut p = [0.0, 0.0];
            for k in 0..links {
                let x = s.x_at_arc_length((k as f64 + 0.5) * l)?;
                let ang = s.slope(x).atan();
                p = [p[0] + l * ang.cos(), p[1] + l * ang.sin()];
                joints.push(p);
            }
            (l, joints)
        }
    };
    let area_error = (s.area() - polygon_area_over_chord(&joints)).abs();
    Ok(LinkageFit {
        links,
        link_length,
        joints,
        area_error,
        relative_error: area_error / s.area(),
    })
}

/// Plain data for the log-log figure: (N, area error) for N in `lo..=hi`.
///
/// # Errors
/// As [`fit`].
pub fn linkage_series(
    s: &Sinusoid,
    lo: usize,
    hi: usize,
    how: Fit,
) -> Result<Vec<(f64, f64)>, SerpentineError> {
    (lo..=hi)
        .map(|n| fit(s, n, how).map(|f| (n as f64, f.area_error)))
        .collect()
}

/// Least-squares slope and intercept of ln(error) against ln(N).
#[must_use]
pub fn loglog_slope(series: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = series
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    super::fit_line(&pts)
}

/// The supplement's lower bound on the area error of any N-link fit,
/// πAλ/(48 N_d²) with N_d = N √((2πA/λ)² + 1) (end of Sec. III).
#[must_use]
pub fn supplement_lower_bound(s: &Sinusoid, links: usize) -> f64 {
    let nd = links as f64 * ((s.k() * s.amplitude).powi(2) + 1.0).sqrt();
    std::f64::consts::PI * s.amplitude * s.wavelength / (48.0 * nd * nd)
}
