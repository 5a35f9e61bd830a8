//! GPU access: the headless [`Context`] and one module per compute pass,
//! each beside its shader in `shaders/`.

pub mod context;

pub use context::{Backend, Context, GpuError};
pub mod field_pass;

/// Every WGSL program snakephase builds, by name, with whether it needs
/// SHADER_F64: `tests/shader_validation.rs` runs naga over each of them, so
/// a broken shader fails `cargo test` even where no adapter exists.
#[must_use]
pub fn shader_sources() -> Vec<(String, String, bool)> {
    use crate::field::Precision;
    let mut out = Vec::new();
    for links in [3, 4, 8, 32] {
        out.push((
            format!("field.wgsl f32 m={links}"),
            field_pass::shader_source(Precision::F32, links),
            false,
        ));
        out.push((
            format!("field.wgsl f64 m={links}"),
            field_pass::shader_source(Precision::F64, links),
            true,
        ));
    }
    out
}

/// The backends the GPU tests run on: `SNAKEPHASE_TEST_BACKENDS`
/// (comma separated, e.g. `vulkan,gl`), default both software adapters.
#[must_use]
pub fn test_backends() -> Vec<Backend> {
    std::env::var("SNAKEPHASE_TEST_BACKENDS")
        .ok()
        .map(|s| {
            s.split(',')
                .filter_map(|b| Backend::parse(b.trim()).ok())
                .collect()
        })
        .unwrap_or_else(|| vec![Backend::Vulkan, Backend::Gl])
}
