//! Periodic orbits of the kinematic model (§3) under a periodic gait
//! ([`snakephase::analysis::kinematic_orbit`]): the fixed points of the passive
//! joints' return map from a lattice of starts and the user's initial
//! state, each with its multipliers and displacement per period, and where
//! every start ends when simulated.

use std::path::PathBuf;

use anyhow::Result;
use serde_json::{json, Value};

use super::orbit::OrbitFiles;
use super::InputError;
use snakephase::analysis::kinematic_orbit::{
    find_orbits, lattice_starts, KinematicOrbit, KinematicOrbitProblem, KinematicSearch,
    SearchOptions,
};
use snakephase::export::{self, OutputError, OutputSet, Table};
use snakephase::plots::orbit_figure::orbit_figure;

/// How the multipliers are read, as every output states it.
pub(crate) const MULTIPLIER_CONVENTION: &str = "multipliers: eigenvalues of the derivative of the \
     passive joints' one-period return map at the orbit; stable when every modulus is below 1";

/// One `orbit kinematic` run, checked.
#[derive(Debug, Clone)]
pub(crate) struct KinematicOrbitJob {
    /// The problem (robot, pair, gaits, period, frame).
    pub(crate) problem: KinematicOrbitProblem,
    /// The gaits as given (`aK=EXPR`), for the outputs.
    pub(crate) gaits: Vec<String>,
    /// The user's initial passive angles (rad, joint order).
    pub(crate) init: Vec<f64>,
    /// Lattice starts per passive joint.
    pub(crate) per_axis: usize,
    /// Search options.
    pub(crate) options: SearchOptions,
    /// Its files.
    pub(crate) files: OrbitFiles,
}

impl KinematicOrbitJob {
    /// The starts: the initial state first, then the lattice.
    #[must_use]
    pub(crate) fn starts(&self) -> Vec<Vec<f64>> {
        let np = self.problem.passive().len();
        let mut out = vec![self.init.clone()];
        for s in lattice_starts(np, self.per_axis) {
            if !out
                .iter()
                .any(|o| o.iter().zip(&s).all(|(a, b)| (a - b).abs() < 1e-9))
            {
                out.push(s);
            }
        }
        out
    }

    /// Declares the outputs before any work.
    ///
    /// # Errors
    /// [`OutputError`] for a bad or repeated path.
    pub(crate) fn plan(&self) -> Result<OutputSet, OutputError> {
        self.files.plan()
    }

    /// Finds the orbits and writes the files asked for, all or nothing.
    ///
    /// # Errors
    /// [`InputError`] for a bad output path or a problem the model
    /// rejects; I/O failures.
    pub(crate) fn run(&self) -> Result<(KinematicSearch, Vec<PathBuf>)> {
        let mut set = self.plan().map_err(InputError::of)?;
        let search = find_orbits(&self.problem, &self.starts(), true, &self.options)
            .map_err(InputError::of)?;
        if let Some(p) = &self.files.json {
            let text = serde_json::to_string_pretty(&self.json_value(&search))?;
            set.stage(p, format!("{text}\n").as_bytes())?;
        }
        if let Some(p) = &self.files.csv {
            set.stage(p, orbit_table(&search.orbits).into_bytes().as_slice())?;
        }
        self.files
            .figure
            .stage(&mut set, || orbit_figure(&self.problem, &search, 1500, 620))?;
        if let Some(gif) = &self.files.gif {
            let o = OrbitFiles::animated(&search.orbits, |o| o.stable)?;
            let backend = self.files.figure.backend;
            super::orbit_animation::stage_kinematic(
                &mut set,
                gif,
                backend,
                &self.problem,
                &o.state,
            )?;
        }
        let written = set.commit()?;
        Ok((search, written))
    }

    /// The JSON of a search: the problem, key `orbits` and key `starts`.
    #[must_use]
    pub(crate) fn json_value(&self, s: &KinematicSearch) -> Value {
        let pb = &self.problem;
        json!({
            "model": "kinematic",
            "robot": {
                "links": pb.snake.links(),
                "link_length": pb.snake.link_length(),
                "commanded": [pb.commanded.first.to_string(), pb.commanded.second.to_string()],
                "passive": pb.passive_names(),
            },
            "gaits": self.gaits,
            "period": pb.period_secs,
            "frame": pb.frame.to_string(),
            "multiplier_convention": MULTIPLIER_CONVENTION,
            "units": "angles rad, positions in link lengths R, times s",
            "orbits": s.orbits,
            "starts": s.starts,
            "command_line": export::command_line(),
            "provenance": export::Provenance::build().to_json(),
        })
    }
}

/// One row per orbit: stability, leading multiplier modulus, the
/// displacement per period, min |det|, lock margin, then each passive
/// joint's angle at t₀ and every multiplier modulus joined by `;`.
#[must_use]
pub(crate) fn orbit_table(orbits: &[KinematicOrbit]) -> Table {
    let joints: Vec<String> = orbits.first().map(|o| o.joints.clone()).unwrap_or_default();
    let mut header: Vec<String> = [
        "orbit",
        "stable",
        "leading_multiplier",
        "dx_per_period",
        "dy_per_period",
        "dtheta_per_period_rad",
        "min_det",
        "lock_margin_rad",
        "residual",
    ]
    .map(String::from)
    .to_vec();
    header.extend(joints.iter().map(|j| format!("{j}_at_t0_rad")));
    header.push("multiplier_moduli".into());
    let mut t = Table::new(&header);
    for (k, o) in orbits.iter().enumerate() {
        let d = o.displacement_body;
        let mut row = vec![
            (k + 1).to_string(),
            o.stable.to_string(),
            format!("{:.6}", o.leading_modulus()),
            format!("{:.9}", d[0]),
            format!("{:.9}", d[1]),
            format!("{:.9}", d[2]),
            format!("{:.6e}", o.min_det),
            format!("{:.6}", o.lock_margin_rad),
            format!("{:.3e}", o.residual),
        ];
        row.extend(o.state.iter().map(|v| format!("{v:.9}")));
        row.push(
            o.floquet
                .iter()
                .map(|m| format!("{:.6}", m.modulus))
                .collect::<Vec<_>>()
                .join(";"),
        );
        t.row(row);
    }
    t
}
