//! Building blocks that turn the robot model and evaluated fields into
//! plain figure layers ([`crate::figure`] knows neither): shape-space field
//! panels ([`fields`]), robot snapshots ([`robot`]), axis labels
//! ([`labels`]), the simulated runs' figures ([`run`], [`run_figure`]),
//! orbits ([`orbit_figure`]), balance curves ([`balance`]) and sweeps
//! ([`sweep`]).

pub mod balance;
pub mod colour;
pub mod fields;
pub mod labels;
pub mod optimize;
pub mod orbit_figure;
pub mod robot;
pub mod run;
pub mod run_figure;
pub mod sweep;

#[cfg(test)]
mod run_tests;
