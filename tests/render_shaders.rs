//! Every render shader parses and validates with naga and translates to
//! GLSL ES 3.00 (the llvmpipe/GL path), with no GPU needed.

use naga::back::glsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};

#[test]
fn figure_pass_shader_validates_and_translates_to_gles() {
    let src = snakephase::render::figure_pass::shader_source();
    let module = naga::front::wgsl::parse_str(&src).expect("WGSL parses");
    let info = Validator::new(ValidationFlags::all(), Capabilities::empty())
        .validate(&module)
        .expect("module validates without extra capabilities");
    for (stage, entry) in [
        (naga::ShaderStage::Vertex, "vs_main"),
        (naga::ShaderStage::Fragment, "fs_main"),
    ] {
        let mut out = String::new();
        let options = glsl::Options {
            version: glsl::Version::Embedded {
                version: 300,
                is_webgl: false,
            },
            ..glsl::Options::default()
        };
        let pipeline = glsl::PipelineOptions {
            shader_stage: stage,
            entry_point: entry.to_string(),
            multiview: None,
        };
        let mut w = glsl::Writer::new(
            &mut out,
            &module,
            &info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        )
        .expect("GLSL writer");
        w.write().expect("GLSL ES 300 output");
        assert!(out.contains("void main"));
    }
}
