//! naga parses and validates every shader snakephase builds, with no GPU.

use naga::valid::{Capabilities, ValidationFlags, Validator};

#[test]
fn every_shader_validates() {
    let sources = snakephase::gpu::shader_sources();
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
    use snakephase::gpu::field_codegen::{eval_point, Output};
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
