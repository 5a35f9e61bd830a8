//! Robot options shared by every command that has them: the link length
//! (every model) and the masses, inertia, springs and dampers of the dynamic
//! model (§4; `simulate dynamic`, `sweep`, `balance`). Each default is one
//! constant here, shown once in help.

use anyhow::Result;
use serde::Deserialize;
use snakephase::model::dynamics::{DynamicModel, DynamicParams};
use snakephase::model::{Joint, Snake};

use super::config::impl_merge;
use super::parse::{with_default, PerJoint};
use super::usage;

/// Default link length R (the unit of x and y).
pub const LINK_LENGTH: f64 = 1.0;
/// Default link mass M^l, kg.
pub const MASS_LINK: f64 = 1.0;
/// Default joint point mass M^j, kg.
pub const MASS_JOINT: f64 = 1.0;
/// Default link moment of inertia J, kg·m².
pub const INERTIA: f64 = 1.0;
/// Default torsional spring on every joint, N·m/rad.
pub const SPRING: f64 = 1.0;
/// Default viscous damper on every joint, N·m·s/rad.
pub const DAMPING: f64 = 1.0;

/// Parameters of the dynamic model (§4): link length, masses, inertia, and
/// a spring and a damper per joint.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[serde(default)]
pub struct DynamicRobotArgs {
    #[arg(long, allow_hyphen_values = true, value_name = "K", help = with_default(
        "Torsional springs k_i, N·m/rad: one value for every joint, or m−1 comma-separated values", SPRING))]
    pub spring: Option<PerJoint>,
    #[arg(long, allow_hyphen_values = true, value_name = "D", help = with_default(
        "Viscous dampers d_i, N·m·s/rad: one value or m−1 values", DAMPING))]
    pub damping: Option<PerJoint>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Link mass M^l, kg", MASS_LINK))]
    pub mass_link: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Joint point mass M^j, kg", MASS_JOINT))]
    pub mass_joint: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Link moment of inertia J, kg·m²", INERTIA))]
    pub inertia: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help = with_default("Link length R, m", LINK_LENGTH))]
    pub link_length: Option<f64>,
}

impl_merge!(DynamicRobotArgs { opt: spring, damping, mass_link, mass_joint, inertia, link_length; });

impl DynamicRobotArgs {
    /// The robot of `links` links.
    ///
    /// # Errors
    /// A usage error for a bad link count or length.
    pub fn snake(&self, links: usize) -> Result<Snake> {
        Snake::new(links, self.link_length.unwrap_or(LINK_LENGTH)).map_err(usage)
    }

    /// The masses, inertia, springs and dampers of a robot with `joints` joints.
    ///
    /// # Errors
    /// A usage error for a spring or damper list of the wrong length.
    pub fn params(&self, joints: usize) -> Result<DynamicParams> {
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
    pub fn model(&self, links: usize, commanded: Joint) -> Result<DynamicModel> {
        let snake = self.snake(links)?;
        let params = self.params(snake.joints())?;
        DynamicModel::new(snake, params, commanded).map_err(usage)
    }

    /// The model with α1 commanded (`sweep`, `balance`).
    ///
    /// # Errors
    /// As [`Self::model`].
    pub fn model_a1(&self, links: usize) -> Result<DynamicModel> {
        self.model(links, Joint::new(1).map_err(usage)?)
    }
}
