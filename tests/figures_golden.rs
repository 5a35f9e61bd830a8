//! Every figure of the catalogue (`snakephase::figures::catalogue`, so
//! figures registered later are covered automatically) built in quick mode
//! at reduced size: computed on lavapipe (Vulkan, f64 fields) and on
//! llvmpipe (GL, f32 fields), every claim must pass on both, and the
//! Vulkan-built figure is rendered on both backends and compared with its
//! golden `tests/golden/figures_<id>.png` by NVIDIA FLIP
//! (`tests/common/golden.rs`; `SNAKEPHASE_UPDATE_GOLDEN=1` rewrites).

mod common;

use common::golden::{check, context, Thresholds};
use snakephase::figures::{catalogue, Env, Options};
use snakephase::gpu::Backend;

/// The render goldens' limits (`tests/render_golden.rs`: lavapipe
/// reproduces its goldens exactly, llvmpipe differs by mean ≤ 1e-5 and
/// p99.9 ≤ 2.2e-3 in heat-map arithmetic; ≥ 10× headroom, well below the
/// mean 0.0156 / p99.9 0.98 of a missing gait loop).
const LIMITS: Thresholds = Thresholds {
    mean: 0.001,
    percentile: 0.999,
    at_percentile: 0.05,
};

const QUICK: Options = Options {
    res: 64,
    scale: 0.5,
    quick: true,
};

/// The scale that keeps a figure within 512 px per side (at most 0.5).
fn golden_scale(fig: &snakephase::figure::Figure) -> f32 {
    let (w, h) = fig.clone().scale(1.0).pixel_size();
    (512.0 / w.max(h) as f32).min(0.5)
}

#[test]
fn every_figure_matches_its_golden_and_passes_its_claims_on_both_backends() {
    let mut failures = Vec::new();
    let vk = context(Backend::Vulkan);
    let gl = context(Backend::Gl);
    for e in catalogue() {
        // Claims on both backends (the GL build computes fields in f32).
        for (backend, ctx) in [("vulkan", &vk), ("gl", &gl)] {
            match (e.build)(&Env { ctx }, &QUICK) {
                Ok(out) => {
                    for c in out.claims.iter().filter(|c| !c.passed) {
                        failures.push(format!(
                            "{} on {backend}: claim failed: {} ({})",
                            e.id, c.statement, c.measured
                        ));
                    }
                    assert!(!out.caption.is_empty(), "{} has no caption", e.id);
                    assert!(!out.claims.is_empty(), "{} checks no claim", e.id);
                }
                Err(err) => failures.push(format!("{} on {backend}: build failed: {err:#}", e.id)),
            }
        }
        let out = match (e.build)(&Env { ctx: &vk }, &QUICK) {
            Ok(o) => o,
            Err(_) => continue,
        };
        let s = golden_scale(&out.figure);
        let fig = out.figure.scale(s);
        let name = format!("figures_{}", e.id.replace('-', "_"));
        if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            check(&name, &fig, LIMITS);
        })) {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
                .unwrap_or_default();
            failures.push(format!("{}: {msg}", e.id));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
