//! snakephase: geometric-phase fields, simulation and figures for multi-link
//! wheeled (non-holonomic) snake robots with passive joints, after Dear et al.,
//! "Locomotion of a multi-link non-holonomic snake robot with passive joints"
//! (IJRR 2020). See `ARCHITECTURE.md` for the data flow and conventions.

#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Numeric kernels index several arrays with one counter, mirroring the WGSL
// twins line by line; iterator rewrites would obscure that correspondence.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod engine;
pub mod export;
pub mod expr;
pub mod field;
pub mod figure;
pub mod gait;
pub mod gpu;
pub mod model;
pub mod numerics;
pub mod optimize;
pub mod plots;
pub mod render;
pub mod report;
pub mod serpentine;
pub mod sim;

#[cfg(test)]
mod shader_tests;
