//! Every figure of the catalogue (`snakephase::figures::catalogue`, so
//! figures registered later are covered automatically) built in quick mode
//! at reduced size: computed on lavapipe (Vulkan, f64 fields) and on
//! llvmpipe (GL, f32 fields), every claim must pass on both, and the
//! Vulkan-built figure is rendered on both backends and compared with its
//! golden `tests/golden/figures_<id>.png` by NVIDIA FLIP
//! (`tests/common/golden.rs`; `SNAKEPHASE_UPDATE_GOLDEN=1` rewrites,
//! `SNAKEPHASE_FIGURES=fig05,fig16` checks only those figures).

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

/// Claims of the paper the simulation does not reproduce, as `(figure id,
/// claim id)`. They are reported as failures in the gallery; here each must
/// still fail (so a fix is noticed and the entry removed), and every other
/// claim must pass.
/// - fig20: the physically scaled robot with the spring and damper fitted
///   to Table 1 reproduces the frequency trends (fig21) but not the
///   amplitude ones: its lag rises with amplitude (0.88 s at 20° to 1.00 s
///   at 70°; measured 1.43 s at 30° to 0.74 s), its loops turn toward the
///   −α_1–α_2 diagonal and its displacement per cycle falls.
/// - fig22: at 0.1 Hz the loop alignment falls with amplitude (ρ 0.80 at
///   20° to 0.25 at 70°), as in fig20.
/// - fig14: the continued balance lag rises with ω (0.19 rad at ω = 0.1 to
///   3.83 rad at ω = 2) and with B1, so under lag the ω half of the paper's
///   text fails and under lead = 2π − lag the B1 half fails.
const KNOWN_FAILING: [(&str, &str); 6] = [
    ("fig14", "phase-falls-with-omega"),
    ("fig14", "lead-rises-with-b1"),
    ("fig20", "loops-turn-with-amplitude"),
    ("fig20", "displacement-grows"),
    ("fig20", "lag-falls-with-amplitude"),
    ("fig22", "amplitude-sweep-turns"),
];

fn known_failing(figure: &str, claim: &str) -> bool {
    KNOWN_FAILING
        .iter()
        .any(|&(f, c)| f == figure && c == claim)
}

#[test]
fn every_figure_matches_its_golden_and_passes_its_claims_on_both_backends() {
    let mut failures = Vec::new();
    let vk = context(Backend::Vulkan);
    let gl = context(Backend::Gl);
    // `SNAKEPHASE_FIGURES=fig05,fig16` restricts the run to those ids (to
    // regenerate or inspect a few goldens); unset, every figure is checked.
    let only = std::env::var("SNAKEPHASE_FIGURES").ok();
    let wanted = |id: &str| {
        only.as_deref()
            .is_none_or(|o| o.split(',').any(|w| w == id))
    };
    for e in catalogue().into_iter().filter(|e| wanted(e.id)) {
        // Claims on both backends (the GL build computes fields in f32).
        for (backend, ctx) in [("vulkan", &vk), ("gl", &gl)] {
            match (e.build)(&Env { ctx }, &QUICK) {
                Ok(out) => {
                    for c in &out.claims {
                        let known = known_failing(e.id, c.id);
                        if c.passed == known {
                            failures.push(format!(
                                "{} on {backend}: claim {} {} (listed as known failing: {known}): {} ({})",
                                e.id,
                                c.id,
                                if c.passed { "passed" } else { "failed" },
                                c.statement,
                                c.measured
                            ));
                        }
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
