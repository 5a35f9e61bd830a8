//! GPU access: the headless [`Context`] and one module per compute pass,
//! each beside its shader in `shaders/`.

pub mod context;

pub use context::{Backend, Context, GpuError};
pub mod field_pass;
