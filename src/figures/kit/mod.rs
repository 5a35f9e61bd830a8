//! Building blocks that turn the robot model and evaluated fields into
//! plain figure layers ([`crate::figure`] knows neither): shape-space field
//! panels ([`fields`]), robot snapshots ([`robot`]) and axis labels
//! ([`labels`]).

pub mod fields;
pub mod labels;
pub mod robot;
pub mod run;
