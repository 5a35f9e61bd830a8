//! The application layer: the one place that decides what runs for a
//! command or a figure. A job takes a checked configuration (built by the
//! command line or by a figure of the catalogue), runs the library, and
//! hands back results and files through [`snakephase::export`]. Jobs print
//! nothing: what a command shows is the command line's business.
//!
//! - [`field`]: shape-space fields on the CPU or the GPU, tiled to a memory
//!   budget, and their `.npy` arrays and figure.
//! - [`simulate`]: kinematic (§3) and dynamic (§4) runs and their summaries.
//! - [`sweep`]: amplitude/frequency sweeps of the dynamic model to CSV,
//!   drawn by [`sweep_figure`].
//! - [`optimize`]: gait optimisation and its best-gait config file.
//! - [`balance`]: harmonic balance of the passive joints and phase maps,
//!   drawn by [`balance_figure`].
//! - [`figure_files`]: the PNG and SVG of a command that draws one figure.
//! - [`orbit`], [`orbit_kinematic`]: periodic orbits of the dynamic and the
//!   kinematic model, with Floquet stability, drawn by [`orbit_figure`] and
//!   animated by [`orbit_animation`].
//! - [`fit`]: springs and dampers fitted to measured phase shifts.
//! - [`serpentine`]: the serpentine supplement's tables.

pub(crate) mod balance;
pub(crate) mod balance_figure;
pub(crate) mod field;
pub(crate) mod figure_files;
pub(crate) mod fit;
pub(crate) mod optimize;
pub(crate) mod orbit;
pub(crate) mod orbit_animation;
pub(crate) mod orbit_figure;
pub(crate) mod orbit_kinematic;
pub(crate) mod serpentine;
pub(crate) mod simulate;
pub(crate) mod sweep;
pub(crate) mod sweep_figure;

pub(crate) use snakephase::report::{signed4, InputError, Stages};
