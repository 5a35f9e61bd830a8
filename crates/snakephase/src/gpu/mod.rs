//! GPU access: the headless [`Context`] and one module per compute pass,
//! each beside its shader in `shaders/`.

pub mod context;

pub use context::{enumerate_adapters, AdapterReport, Backend, Context, GpuError};
pub mod field_codegen;
mod field_codegen_dense;
pub mod field_pass;
pub mod readback;

/// Every WGSL program snakephase builds, by name, with whether it needs
/// SHADER_F64: `tests/shader_validation.rs` runs naga over each of them, so
/// a broken shader fails `cargo test` even where no adapter exists.
#[must_use]
#[cfg(test)]
pub(crate) fn shader_sources() -> Vec<(String, String, bool)> {
    use crate::field::Precision;
    use field_codegen::Output;
    let mut sources = Vec::new();
    let precisions = [
        (Precision::F32, "f32", false),
        (Precision::F64, "f64", true),
    ];
    for (links, ci, cj, output) in [
        (3, 0, 1, Output::Curl(0)),
        (4, 0, 2, Output::Row(3)),
        (8, 0, 1, Output::Det),
        (12, 2, 5, Output::Curl(5)),
        (32, 0, 1, Output::Row(0)),
        (3, 0, 1, Output::Total(1)),
        (4, 1, 2, Output::Total(0)),
        (6, 1, 4, Output::Total(2)),
    ] {
        for (p, name, f64) in precisions {
            sources.push((
                format!("field_pass.wgsl {name} m={links} ({ci},{cj}) {output:?}"),
                field_pass::shader_source(p, links, ci, cj, output),
                f64,
            ));
        }
    }
    // Several outputs from one solve, as `field --component a,b` runs them.
    let outs = [
        Output::Curl(0),
        Output::Row(1),
        Output::Det,
        Output::Total(2),
    ];
    for (links, ci, cj) in [(3, 0, 1), (12, 2, 5)] {
        for (p, name, f64) in precisions {
            sources.push((
                format!("field_pass.wgsl {name} m={links} ({ci},{cj}) {outs:?}"),
                field_pass::shader_source_many(p, links, ci, cj, &outs),
                f64,
            ));
        }
    }
    sources
}
