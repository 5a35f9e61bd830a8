//! naga parses and validates every shader snakephase builds, with no GPU:
//! the field passes (every generated variant, f32 and f64, and their GLSL ES
//! translation for the GL backend) and the figure pass.

mod field {
    use naga::valid::{Capabilities, ValidationFlags, Validator};

    #[test]
    fn every_shader_validates() {
        let sources = crate::gpu::shader_sources();
        assert!(!sources.is_empty());
        for (name, src, f64) in sources {
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
            let caps = if f64 {
                Capabilities::FLOAT64
            } else {
                Capabilities::empty()
            };
            Validator::new(ValidationFlags::all(), caps)
                .validate(&module)
                .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
            // The GL backend translates to GLSL ES: f32 shaders must get through it too.
            if !f64 {
                let info = Validator::new(ValidationFlags::all(), caps)
                    .validate(&module)
                    .unwrap();
                let mut out = String::new();
                let opts = naga::back::glsl::Options {
                    version: naga::back::glsl::Version::Embedded {
                        version: 310,
                        is_webgl: false,
                    },
                    ..Default::default()
                };
                for ep in &module.entry_points {
                    let pipeline = naga::back::glsl::PipelineOptions {
                        shader_stage: ep.stage,
                        entry_point: ep.name.clone(),
                        multiview: None,
                    };
                    out.clear();
                    naga::back::glsl::Writer::new(
                        &mut out,
                        &module,
                        &info,
                        &opts,
                        &pipeline,
                        naga::proc::BoundsCheckPolicies::default(),
                    )
                    .and_then(|mut w| w.write().map(|_| ()))
                    .unwrap_or_else(|e| panic!("{name} -> GLSL: {e}"));
                }
            }
        }
    }

    /// The generated per-point solve grows linearly in the number of links (the
    /// chained solve; a dense LU grew like m³): doubling m from 16 to 32 at
    /// most a bit more than doubles the source, for every output kind.
    #[test]
    fn generated_solve_grows_linearly_in_m() {
        use crate::gpu::field_codegen::{eval_point, Output};
        for out in [
            Output::Row(3),
            Output::Curl(0),
            Output::Total(1),
            Output::Det,
        ] {
            let (s16, s32) = (
                eval_point(16, 0, 5, out).len(),
                eval_point(32, 0, 5, out).len(),
            );
            assert!(
                s32 * 10 < s16 * 22,
                "{out:?}: {s16} B at m = 16, {s32} B at m = 32"
            );
        }
    }
}

mod figure {
    use naga::back::glsl;
    use naga::valid::{Capabilities, ValidationFlags, Validator};

    #[test]
    fn figure_pass_shader_validates_and_translates_to_gles() {
        let src = crate::render::figure_pass::shader_source();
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
}
