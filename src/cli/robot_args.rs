//! Robot parameters shared by the commands that run the dynamic model with
//! the same spring and damping on every joint (`balance`, `sweep`).

use anyhow::Result;

use super::usage;
use crate::model::dynamics::{DynamicModel, DynamicParams};
use crate::model::{Joint, Snake};

/// Link, joint, spring and damping parameters of the dynamic model (§4),
/// uniform over the joints; all default to 1 as in Fig 13.
#[derive(Debug, Clone, clap::Args)]
pub struct UniformDynamicArgs {
    /// Spring on every joint, N·m/rad [default: 1].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub spring: f64,
    /// Damping on every joint, N·m·s/rad [default: 1].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub damping: f64,
    /// Link mass, kg [default: 1].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mass_link: f64,
    /// Joint mass, kg [default: 1].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mass_joint: f64,
    /// Link inertia, kg·m² [default: 1].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub inertia: f64,
    /// Link length R [default: 1].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub link_length: f64,
}

impl UniformDynamicArgs {
    /// The validated model of an m-link robot with α1 commanded.
    ///
    /// # Errors
    /// [`super::UsageError`] for a bad link count or negative parameters.
    pub fn model(&self, links: usize) -> Result<DynamicModel> {
        let snake = Snake::new(links, self.link_length).map_err(usage)?;
        let joints = snake.joints();
        let params = DynamicParams {
            mass_link_kg: self.mass_link,
            mass_joint_kg: self.mass_joint,
            inertia_kg_m2: self.inertia,
            spring_nm_per_rad: vec![self.spring; joints],
            damping_nms_per_rad: vec![self.damping; joints],
        };
        DynamicModel::new(snake, params, Joint::new(1).map_err(usage)?).map_err(usage)
    }
}
