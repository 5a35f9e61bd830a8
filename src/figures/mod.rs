//! The figure catalogue: one function per simulated figure of the
//! paper (Dear et al., IJRR 2020, Figs 4–24) and the serpentine supplement.
//! Each [`Entry::build`] computes its data, lays out a [`snakephase::figure::Figure`],
//! writes a caption (what is shown, the parameters, and the paper's claim) and
//! checks the claim numerically into a [`Claim`]. A claim that fails is
//! reported with `passed = false`, never hidden and never an `Err`; `Err` is for
//! real failures (GPU errors, a solver that could not run).
//!
//! This module owns the framework ([`Options`], [`Env`], [`FigureOutput`],
//! [`catalogue`]); the `figures` command owns writing PNGs, data and the gallery.

use snakephase::figure::Figure;

pub(crate) mod fig04;
pub(crate) mod fig05;
pub(crate) mod fig09;
pub(crate) mod fig12;
pub(crate) mod fig14;
pub(crate) mod fig15;
pub(crate) mod supp_fig1;
pub(crate) mod supp_friction;
pub(crate) mod supp_linkage;

pub(crate) mod fig06;
pub(crate) mod fig07;
pub(crate) mod fig08;
pub(crate) mod fig10;
pub(crate) mod fig11;
pub(crate) mod fig13;
pub(crate) mod fig16;
pub(crate) mod fig20;
pub(crate) mod fig21;
pub(crate) mod fig22;
pub(crate) mod fig23;
pub(crate) mod fig24;
pub(crate) mod opt_fig;
pub(crate) mod sweepfig;

/// Runs, per-window statistics, the standard panels and claims of the simulated figures.
pub(crate) mod simkit;

#[cfg(test)]
mod golden_tests;

/// Size and quality knobs shared by every figure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Options {
    /// Field grid points per axis for shape-space height maps (default 256).
    pub(crate) res: usize,
    /// Output pixel scale: the PNG is `width × scale` by `height × scale` (default 1).
    pub(crate) scale: f32,
    /// Reduced sizes and durations, for golden tests.
    pub(crate) quick: bool,
    /// Lay quick figures out at their published size all the same (golden
    /// tests of the published layout from quick data).
    pub(crate) published_layout: bool,
}

impl Options {
    /// The figure size in logical px: `quick` in quick mode (unless
    /// [`Self::published_layout`]), else `published`.
    #[must_use]
    pub(crate) fn size(&self, quick: (u32, u32), published: (u32, u32)) -> (u32, u32) {
        if self.quick && !self.published_layout {
            quick
        } else {
            published
        }
    }
}

impl Default for Options {
    fn default() -> Self {
        Self {
            res: 256,
            scale: 1.0,
            quick: false,
            published_layout: false,
        }
    }
}

/// What a figure builds with: one GPU context for both compute (field
/// passes) and rendering.
pub(crate) struct Env<'a> {
    /// The headless device/queue.
    pub(crate) ctx: &'a snakephase::gpu::Context,
}

/// One claim of the paper and what the figure measured for it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Claim {
    /// Short stable id, unique within its figure (`"lag-locks"`): what lists
    /// of claims (the known-failing list of the tests) refer to.
    pub(crate) id: &'static str,
    /// The paper's claim, in words.
    pub(crate) statement: String,
    /// What was measured (numbers, with tolerances).
    pub(crate) measured: String,
    /// Whether the measurement supports the claim.
    pub(crate) passed: bool,
}

impl Claim {
    /// A checked claim.
    #[must_use]
    pub(crate) fn new(
        id: &'static str,
        statement: impl Into<String>,
        measured: impl Into<String>,
        passed: bool,
    ) -> Self {
        Self {
            id,
            statement: statement.into(),
            measured: measured.into(),
            passed,
        }
    }
}

/// A data file written beside the figure's PNG (CSV or .npy bytes).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DataFile {
    /// File name, e.g. `"fig06_lag.csv"` (no directory).
    pub(crate) name: String,
    /// File contents.
    pub(crate) bytes: Vec<u8>,
}

/// Everything one figure produces.
pub(crate) struct FigureOutput {
    /// The figure to render.
    pub(crate) figure: Figure,
    /// Caption: what is shown, parameters (which were chosen), the claim.
    pub(crate) caption: String,
    /// Parameters as (name, value) for the gallery.
    pub(crate) params: Vec<(String, String)>,
    /// The paper's claims, checked.
    pub(crate) claims: Vec<Claim>,
    /// Data files to write beside the PNG.
    pub(crate) data: Vec<DataFile>,
}

impl FigureOutput {
    /// A figure with its caption and no parameters, claims or data yet.
    #[must_use]
    pub(crate) fn new(figure: Figure, caption: impl Into<String>) -> Self {
        Self {
            figure,
            caption: caption.into(),
            params: Vec::new(),
            claims: Vec::new(),
            data: Vec::new(),
        }
    }

    /// Adds a gallery parameter `name = value`.
    #[must_use]
    pub(crate) fn param(mut self, name: impl Into<String>, value: impl Into<String>) -> Self {
        self.params.push((name.into(), value.into()));
        self
    }

    /// Adds checked claims.
    #[must_use]
    pub(crate) fn claims(mut self, claims: impl IntoIterator<Item = Claim>) -> Self {
        self.claims.extend(claims);
        self
    }

    /// Adds a data file `name` (no directory) with contents `bytes`.
    #[must_use]
    pub(crate) fn data(mut self, name: impl Into<String>, bytes: Vec<u8>) -> Self {
        self.data.push(DataFile {
            name: name.into(),
            bytes,
        });
        self
    }
}

/// A figure builder.
pub(crate) type BuildFn = fn(&Env, &Options) -> anyhow::Result<FigureOutput>;

/// One catalogue entry.
#[derive(Clone, Copy)]
pub(crate) struct Entry {
    /// Id as the CLI takes it (`fig04`, `supp-fig1`).
    pub(crate) id: &'static str,
    /// Short title for the gallery and summary table.
    pub(crate) title: &'static str,
    /// The builder.
    pub(crate) build: BuildFn,
}

/// Every figure, in paper order (supplement last). Registration is one line
/// per figure, `e("fig04", "title", fig04::build),`, in any order: the list
/// is sorted by `order_key`.
#[must_use]
#[rustfmt::skip]
pub(crate) fn catalogue() -> Vec<Entry> {
    let mut v: Vec<Entry> = vec![
        e("fig04", "dA_x and dA_θ of the 3-link robot", fig04::build),
        e("fig05", "dJ of α_{i+2} at α_{i+2} = π − ε", fig05::build),
        e("fig12", "the ξ_x vector field with a crossing of α1 = α2", fig12::build),
        e("fig14", "phase against B1 and ω: harmonic balance and simulation", fig14::build),
        e("fig15", "gaits of phase 150° and 80° over dA_x", fig15::build),
        e("fig09", "dJ_i at α_i = ½(α_{i−1}+α_{i+1}) − ε", fig09::build),
        e("supp-fig1", "δ_{opt} exact vs 4.10/N + 2.15/N²", supp_fig1::build),
        e("supp-linkage", "N-link linkage area error, log-log", supp_linkage::build),
        e("supp-friction", "friction snake: simulated optimum δ vs δ_{opt}(N)", supp_friction::build),
        e("fig06", "Lag locks, lead oscillates", fig06::build),
        e("fig07", "Passive joints of a 6-link robot", fig07::build),
        e("fig08", "5-link zig-zag snapshot", fig08::build),
        e("fig10", "Non-adjacent inputs: stable and singular", fig10::build),
        e("fig11", "Shaping controller (eq 14)", fig11::build),
        e("fig13", "Dynamic: springs off and on", fig13::build),
        e("fig16", "Stabilising controller", fig16::build),
        e("fig20", "Amplitude sweep, 3 links (simulation)", fig20::build),
        e("fig21", "Frequency sweep, 3 links (simulation)", fig21::build),
        e("fig22", "Simulated sweeps at tuned values", fig22::build),
        e("fig23", "Offset ramp, 4 links", fig23::build),
        e("fig24", "Navigation around an obstacle", fig24::build),
        e("opt-fig", "Optimised gaits beside Figs 6 and 15", opt_fig::build),
    ];
    v.sort_by_key(|x| order_key(x.id));
    v
}

/// Shorthand for a catalogue line.
const fn e(id: &'static str, title: &'static str, build: BuildFn) -> Entry {
    Entry { id, title, build }
}

/// Sort key for paper order: `figNN` by number, `supp-figN` after them.
fn order_key(id: &str) -> (u32, u32) {
    let num = |s: &str| s.parse::<u32>().unwrap_or(u32::MAX);
    if let Some(n) = id.strip_prefix("supp-fig") {
        (1, num(n))
    } else if let Some(n) = id.strip_prefix("fig") {
        (0, num(n))
    } else {
        (2, 0)
    }
}

/// Formats a claim check `value` against a bound for the `measured` text.
#[must_use]
pub(crate) fn fmt_num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// The field precision to use on `ctx`: f64 where the adapter has it
/// (lavapipe), f32 otherwise (llvmpipe).
#[must_use]
pub(crate) fn precision_for(ctx: &snakephase::gpu::Context) -> snakephase::field::Precision {
    if ctx.has_f64() {
        snakephase::field::Precision::F64
    } else {
        snakephase::field::Precision::F32
    }
}

/// GPU memory budget of one field-pass tile (bytes).
pub(crate) const FIELD_BUDGET_BYTES: u64 = 64 << 20;

/// Evaluates each component over `grid` with one field pass (one pass per
/// number of links, reused for every component).
///
/// # Errors
/// GPU failures, or a component the grid cannot give.
pub(crate) fn eval_fields(
    env: &Env,
    grid: &snakephase::field::ShapeGrid,
    comps: &[snakephase::field::Component],
) -> anyhow::Result<Vec<snakephase::field::Field>> {
    let precision = precision_for(env.ctx);
    snakephase::engine::FieldJob::gpu(grid.clone(), comps.to_vec(), precision, FIELD_BUDGET_BYTES)
        .evaluate_gpu(env.ctx, precision)
}

/// Valid values of channel `c` of a field, with their grid indices.
#[must_use]
pub(crate) fn valid_values(f: &snakephase::field::Field, c: usize) -> Vec<(usize, usize, f64)> {
    let mut v = Vec::new();
    for iy in 0..f.ny() {
        for ix in 0..f.nx() {
            if let Some(x) = f.get(ix, iy, c) {
                if x.is_finite() {
                    v.push((ix, iy, x));
                }
            }
        }
    }
    v
}

/// A CSV of a scalar field channel: `a_i,a_j,value` per valid point.
#[must_use]
pub(crate) fn field_csv(f: &snakephase::field::Field, c: usize) -> Vec<u8> {
    let g = &f.grid;
    let mut t = snakephase::export::Table::new(&[
        format!("a{}", g.commanded.first.number()),
        format!("a{}", g.commanded.second.number()),
        f.component.name(),
    ]);
    for (ix, iy, v) in valid_values(f, c) {
        t.row([g.x.at(ix), g.y.at(iy), v]);
    }
    t.into_bytes()
}

/// A display copy of `f` with values squashed to atan(k·v)/k, k = 1/median|v|
/// (rounded to two digits), so a field that blows up near a singular line
/// still shows its structure. atan is odd and increasing, so signs and
/// symmetries are kept; claims are checked on the raw field.
#[must_use]
pub(crate) fn squashed(f: &snakephase::field::Field) -> snakephase::field::Field {
    use snakephase::field::{Arctan, Values};
    let mut mags: Vec<f64> = (0..f.channels())
        .flat_map(|c| valid_values(f, c).into_iter().map(|v| v.2.abs()))
        .collect();
    if mags.is_empty() {
        return f.clone();
    }
    mags.sort_by(f64::total_cmp);
    let med = mags[mags.len() / 2].max(1e-12);
    let k = {
        let raw = 1.0 / med;
        let p = 10f64.powf(raw.log10().floor() - 1.0);
        (raw / p).round() * p
    };
    let a = Arctan(k);
    let mut out = f.clone();
    match &mut out.values {
        Values::F32(v) => v
            .iter_mut()
            .for_each(|x| *x = a.apply(f64::from(*x)) as f32),
        Values::F64(v) => v.iter_mut().for_each(|x| *x = a.apply(*x)),
    }
    out.arctan = Some(a);
    out
}

/// Smallest row-normalised determinant (the `det` component) at which a
/// point counts as regular for a claim: the height functions are unbounded
/// at singular configurations, and within this distance of one an f32
/// evaluation has lost every digit.
pub(crate) const REGULAR_DET: f64 = 1e-2;

/// Values of channel `c` of `f` at the points where `det` (the `det`
/// component over the same grid) is at least [`REGULAR_DET`] in magnitude.
#[must_use]
pub(crate) fn regular_values(
    f: &snakephase::field::Field,
    det: &snakephase::field::Field,
    c: usize,
) -> Vec<(usize, usize, f64)> {
    valid_values(f, c)
        .into_iter()
        .filter(|&(ix, iy, _)| det.get(ix, iy, 0).is_some_and(|d| d.abs() >= REGULAR_DET))
        .collect()
}

/// A display copy of `f` with the points where `det` (the `det` component
/// over the same grid) is below [`REGULAR_DET`] in magnitude masked: the
/// points a claim does not check are not drawn either.
#[must_use]
pub(crate) fn regular_only(
    f: &snakephase::field::Field,
    det: &snakephase::field::Field,
) -> snakephase::field::Field {
    let mut out = f.clone();
    for iy in 0..f.ny() {
        for ix in 0..f.nx() {
            if det.get(ix, iy, 0).is_none_or(|d| d.abs() < REGULAR_DET) {
                out.valid[iy * f.nx() + ix] = false;
            }
        }
    }
    out
}

/// dJ of joint `joint` of a 4-link robot with unit links over the commanded
/// pair `cmd` on [−π, π]² (`opts.res` points per axis), with `joint` fixed
/// by `slice` (Figs 5 and 9); returns (dJ, det) over the same grid.
///
/// # Errors
/// Bad joints or slice, GPU failures.
pub(crate) fn dj_on_slice(
    env: &Env,
    opts: &Options,
    cmd: (usize, usize),
    joint: usize,
    slice: snakephase::field::Slice,
) -> anyhow::Result<(snakephase::field::Field, snakephase::field::Field)> {
    use snakephase::field::{Axis, Component, ShapeGrid};
    let snake = snakephase::model::Snake::new(4, 1.0)?;
    let commanded = snakephase::model::Commanded::new(&snake, cmd.0, cmd.1)?;
    let ax = Axis::new(-std::f64::consts::PI, std::f64::consts::PI, opts.res)?;
    let grid = ShapeGrid::new(snake, commanded, ax, ax).with_slice(snake.joint(joint)?, slice)?;
    let comps = [Component::DJ(snake.joint(joint)?), Component::Det];
    let mut fields = eval_fields(env, &grid, &comps)?.into_iter();
    match (fields.next(), fields.next()) {
        (Some(dj), Some(det)) => Ok((dj, det)),
        _ => anyhow::bail!("the field pass returned fewer fields than asked for"),
    }
}
