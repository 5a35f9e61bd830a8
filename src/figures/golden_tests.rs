//! Every figure of the catalogue ([`super::catalogue`]), one
//! test per figure so a failure names it (`catalogue_is_covered` fails
//! when a figure is registered without its test): built in quick mode on
//! lavapipe (Vulkan, f64 fields) and on llvmpipe (GL, f32 fields), every
//! claim must pass on both, and the Vulkan-built figure is rendered on both
//! backends at reduced size and compared with its golden
//! `tests/golden/figures_<id>.png` by NVIDIA FLIP, and the same quick data
//! laid out at the published size with `figures_<id>_published.png`
//! ([`snakephase::render::golden`]; `SNAKEPHASE_UPDATE_GOLDEN=1` rewrites;
//! `cargo test --bin snakephase golden_tests::fig05` runs one).

use snakephase::gpu::{Backend, Context};

use super::{catalogue, Env, Options};
use crate::golden::{check, LIMITS};

/// A context on `backend`, or a panic naming what is missing.
fn context(backend: Backend) -> Context {
    Context::new(backend).unwrap_or_else(|e| panic!("no {backend:?} adapter: {e}"))
}

const QUICK: Options = Options {
    res: 64,
    scale: 0.5,
    quick: true,
    published_layout: false,
};

/// Quick data laid out at the published size (the published runs are too
/// slow for a debug test; the layout depends on the size only).
const PUBLISHED: Options = Options {
    published_layout: true,
    ..QUICK
};

/// The scale that keeps a figure within 512 px per side (at most 0.5).
fn golden_scale(fig: &snakephase::figure::Figure) -> f32 {
    let (w, h) = fig.clone().scale(1.0).pixel_size();
    (512.0 / w.max(h) as f32).min(0.5)
}

/// Claims of the paper the simulation does not reproduce, as `(figure id,
/// claim id)`. They are reported as failures in the gallery, each figure's
/// caption says why (and the README lists them); here each must still fail
/// (so a fix is noticed and the entry removed), and every other claim must
/// pass.
/// - fig20: the physically scaled robot with the spring and damper fitted
///   to Table 1 reproduces the frequency trends (fig21) but not the
///   amplitude ones: its lag rises with amplitude (0.88 s at 20° to 1.00 s
///   at 70°; measured 1.43 s at 30° to 0.74 s), its loops turn toward the
///   −α_1–α_2 diagonal and its displacement per steady cycle falls; no
///   plausible spring and damper reverse the lag's trend
///   (`figures::sweepfig`'s test).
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

/// Builds figure `id` on both backends, checks its claims and its golden;
/// panics with every failure.
fn check_figure(id: &str) {
    let Some(e) = catalogue().into_iter().find(|e| e.id == id) else {
        panic!("{id} is not in the catalogue");
    };
    let mut failures = Vec::new();
    let vk = context(Backend::Vulkan);
    let gl = context(Backend::Gl);
    let mut built = None;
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
                // The data files a figure writes hold finite numbers only.
                for d in out.data.iter().filter(|d| d.name.ends_with(".csv")) {
                    if let Err(err) = snakephase::export::check_finite_csv(
                        std::path::Path::new(&d.name),
                        &d.bytes,
                    ) {
                        failures.push(format!("{} on {backend}: {err}", e.id));
                    }
                }
                if backend == "vulkan" {
                    built = Some(out.figure);
                }
            }
            Err(err) => failures.push(format!("{} on {backend}: build failed: {err:#}", e.id)),
        }
    }
    let quick_size = built.as_ref().map(|f| (f.width, f.height));
    let published = match (e.build)(&Env { ctx: &vk }, &PUBLISHED) {
        // A figure whose size does not depend on quick mode has one golden.
        Ok(out) if Some((out.figure.width, out.figure.height)) == quick_size => None,
        Ok(out) => Some(out.figure),
        Err(err) => {
            failures.push(format!("{} published layout: build failed: {err:#}", e.id));
            None
        }
    };
    let base = format!("figures_{}", e.id.replace('-', "_"));
    for (name, figure) in [
        (base.clone(), built),
        (format!("{base}_published"), published),
    ] {
        let Some(figure) = figure else { continue };
        let s = golden_scale(&figure);
        let fig = figure.scale(s);
        if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            check(&name, &fig, LIMITS);
        })) {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
                .unwrap_or_default();
            failures.push(format!("{name}: {msg}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// One `#[test]` per figure id (the test name is the id with `-` as `_`).
macro_rules! figure_tests {
    ($($name:ident => $id:literal),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                check_figure($id);
            }
        )*
        /// The ids that have a test above.
        const TESTED: &[&str] = &[$($id),*];
    };
}

figure_tests! {
    fig04 => "fig04",
    fig05 => "fig05",
    fig06 => "fig06",
    fig07 => "fig07",
    fig08 => "fig08",
    fig09 => "fig09",
    fig10 => "fig10",
    fig11 => "fig11",
    fig12 => "fig12",
    fig13 => "fig13",
    fig14 => "fig14",
    fig15 => "fig15",
    fig16 => "fig16",
    fig20 => "fig20",
    fig21 => "fig21",
    fig22 => "fig22",
    fig23 => "fig23",
    fig24 => "fig24",
    supp_fig1 => "supp-fig1",
    supp_friction => "supp-friction",
    supp_linkage => "supp-linkage",
    opt_fig => "opt-fig",
}

/// Every catalogue figure has its test (add it to `figure_tests!`).
#[test]
fn catalogue_is_covered() {
    let missing: Vec<&str> = catalogue()
        .into_iter()
        .map(|e| e.id)
        .filter(|id| !TESTED.contains(id))
        .collect();
    assert!(
        missing.is_empty(),
        "figures without a golden test: {missing:?}"
    );
}
