//! Building blocks that turn the robot model and evaluated fields into
//! plain figure layers ([`crate::figure`] knows neither): shape-space field
//! panels ([`fields`]), robot snapshots ([`robot`]), axis labels
//! ([`labels`]) and the simulated figures' runs, panels and claims ([`sim`]).

pub mod fields;
pub mod labels;
pub mod robot;
pub mod run;
pub mod sim;
