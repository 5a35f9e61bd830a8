//! Robot options shared by every command that has them, each declared once
//! here: the number of links and the link length (every model), the
//! commanded pair and the event tolerances of the kinematic model (§3), and
//! the masses, inertia, springs and dampers of the dynamic model (§4;
//! `simulate dynamic`, `sweep`, `balance`, `orbit dynamic`, `optimize
//! dynamic`). Each default is one constant here, shown once in help.
//! (`fit` has its own link length and masses: the scaled robot it fits;
//! `serpentine` takes ranges of link counts of other models.)

use anyhow::Result;
use serde::Deserialize;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Commanded, Joint, Snake};
use snakephase::sim::kinematic::{DEFAULT_DET_TOL, DEFAULT_LOCK_TOL};

use super::config::impl_merge;
use super::parse::{positive, with_default, JointPair, PerJoint};
use super::usage;

/// Default number of links m of every command's robot: the three-link
/// robot of the paper's kinematic examples (Figs 4, 5) and of its dynamic
/// fit to Table 1 (`fit`, `sweep`, Figs 20–22). Longer robots (the 4-link
/// runs of Figs 6, 10 and 13) are asked for with `--links`.
pub(crate) const LINKS: usize = 3;
/// Default commanded joints of the kinematic model (1-based).
pub(crate) const COMMANDED: (usize, usize) = (1, 2);
/// Default link length R (the unit of x and y).
pub(crate) const LINK_LENGTH: f64 = 1.0;
/// Default link mass M^l, kg.
pub(crate) const MASS_LINK: f64 = 1.0;
/// Default joint point mass M^j, kg.
pub(crate) const MASS_JOINT: f64 = 1.0;
/// Default link moment of inertia J, kg·m².
pub(crate) const INERTIA: f64 = 1.0;
/// Default torsional spring on every joint, N·m/rad.
pub(crate) const SPRING: f64 = 1.0;
/// Default viscous damper on every joint, N·m·s/rad.
pub(crate) const DAMPING: f64 = 1.0;

/// `--links`: the number of links of the robot.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct LinksArg {
    #[arg(long, help = with_default("Number of links m (3..=32)", LINKS))]
    pub(crate) links: Option<usize>,
}

impl_merge!(LinksArg { opt: links; });

impl LinksArg {
    /// The number of links asked for, else [`LINKS`].
    pub(crate) fn get(&self) -> usize {
        self.links.unwrap_or(LINKS)
    }
}

/// `--link-length`: the link length R, the unit of the positions.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct LinkLengthArg {
    #[arg(long, allow_hyphen_values = true, help = with_default(
        "Link length R, m (the unit of the positions x, y)", LINK_LENGTH))]
    pub(crate) link_length: Option<f64>,
}

impl_merge!(LinkLengthArg { opt: link_length; });

impl LinkLengthArg {
    /// The link length asked for, else [`LINK_LENGTH`].
    pub(crate) fn get(&self) -> f64 {
        self.link_length.unwrap_or(LINK_LENGTH)
    }
}

/// The robot of the kinematic model (§3): its links, link length and the
/// two commanded joints.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct KinematicRobotArgs {
    /// Number of links.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) links: LinksArg,
    #[arg(long, value_name = "I,J", help = with_default(
        "The two commanded joints i,j (1-based, 1,2 or a1,a2)",
        format!("{},{}", COMMANDED.0, COMMANDED.1)))]
    pub(crate) commanded: Option<JointPair>,
    /// Link length.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) link_length: LinkLengthArg,
}

impl_merge!(KinematicRobotArgs { opt: commanded; nested: links, link_length; });

impl KinematicRobotArgs {
    /// The robot.
    ///
    /// # Errors
    /// A usage error for a bad link count or length.
    pub(crate) fn snake(&self) -> Result<Snake> {
        Snake::new(self.links.get(), self.link_length.get()).map_err(usage)
    }

    /// The commanded joint numbers (1-based), else [`COMMANDED`].
    pub(crate) fn commanded_numbers(&self) -> (usize, usize) {
        self.commanded.map_or(COMMANDED, JointPair::numbers)
    }

    /// The commanded pair of `snake`.
    ///
    /// # Errors
    /// A usage error for a joint the robot lacks or a repeated joint.
    pub(crate) fn commanded(&self, snake: &Snake) -> Result<Commanded> {
        let (i, j) = self.commanded_numbers();
        Commanded::new(snake, i, j).map_err(usage)
    }
}

/// The events that stop a kinematic run: a singular configuration and a
/// locked joint.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct EventArgs {
    #[arg(long, help = with_default("Singular-configuration event: |det/det_0| threshold", DEFAULT_DET_TOL))]
    pub(crate) det_tol: Option<f64>,
    #[arg(long, help = with_default("Locking event: distance from ±pi, rad", DEFAULT_LOCK_TOL))]
    pub(crate) lock_tol: Option<f64>,
}

impl_merge!(EventArgs { opt: det_tol, lock_tol; });

impl EventArgs {
    /// The singular-configuration threshold, if given.
    ///
    /// # Errors
    /// A usage error when it is not positive.
    pub(crate) fn det_tol(&self) -> Result<Option<f64>> {
        self.det_tol.map(|d| positive("det-tol", d)).transpose()
    }

    /// The locking distance, if given.
    ///
    /// # Errors
    /// A usage error when it is not positive.
    pub(crate) fn lock_tol(&self) -> Result<Option<f64>> {
        self.lock_tol.map(|l| positive("lock-tol", l)).transpose()
    }
}

/// Parameters of the dynamic model (§4): link length, masses, inertia, and
/// a spring and a damper per joint.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct DynamicRobotArgs {
    #[arg(long, allow_hyphen_values = true, value_name = "K", help = with_default(
        "Torsional springs k_i, N·m/rad: one value for every joint, or m−1 comma-separated values", SPRING))]
    pub(crate) spring: Option<PerJoint>,
    #[arg(long, allow_hyphen_values = true, value_name = "D", help = with_default(
        "Viscous dampers d_i, N·m·s/rad: one value or m−1 values", DAMPING))]
    pub(crate) damping: Option<PerJoint>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Link mass M^l, kg", MASS_LINK))]
    pub(crate) mass_link: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Joint point mass M^j, kg", MASS_JOINT))]
    pub(crate) mass_joint: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Link moment of inertia J, kg·m²", INERTIA))]
    pub(crate) inertia: Option<f64>,
    /// Link length.
    #[command(flatten)]
    #[serde(flatten)]
    pub(crate) link_length: LinkLengthArg,
}

impl_merge!(DynamicRobotArgs { opt: spring, damping, mass_link, mass_joint, inertia; nested: link_length; });

impl DynamicRobotArgs {
    /// The robot of `links` links.
    ///
    /// # Errors
    /// A usage error for a bad link count or length.
    pub(crate) fn snake(&self, links: usize) -> Result<Snake> {
        Snake::new(links, self.link_length.get()).map_err(usage)
    }

    /// The masses, inertia, springs and dampers of a robot with `joints` joints.
    ///
    /// # Errors
    /// A usage error for a spring or damper list of the wrong length.
    pub(crate) fn params(&self, joints: usize) -> Result<DynamicParams> {
        let list = |name: &str, v: &Option<PerJoint>, d: f64| match v {
            Some(p) => p.values(name, joints),
            None => Ok(vec![d; joints]),
        };
        Ok(DynamicParams {
            mass_link_kg: self.mass_link.unwrap_or(MASS_LINK),
            mass_joint_kg: self.mass_joint.unwrap_or(MASS_JOINT),
            inertia_kg_m2: self.inertia.unwrap_or(INERTIA),
            spring_nm_per_rad: list("spring", &self.spring, SPRING)?,
            damping_nms_per_rad: list("damping", &self.damping, DAMPING)?,
        })
    }

    /// The validated model of an m-link robot with `commanded` driven.
    ///
    /// # Errors
    /// A usage error for a bad link count, parameter or joint.
    pub(crate) fn model(&self, links: usize, commanded: Joint) -> Result<DynamicModel> {
        let snake = self.snake(links)?;
        let params = self.params(snake.joints())?;
        DynamicModel::new(snake, params, commanded).map_err(usage)
    }

    /// The model with α1 commanded (`sweep`, `balance`).
    ///
    /// # Errors
    /// As [`Self::model`].
    pub(crate) fn model_a1(&self, links: usize) -> Result<DynamicModel> {
        self.model(links, Joint::new(1).map_err(usage)?)
    }
}
