//! Options that several commands take and that are not about the robot,
//! each declared once here: the GPU backend, `--timing`, and the output
//! files `--csv`, `--json`, `--npy`, `--png`, `--svg` and `--gif`. A command
//! flattens the groups it takes (`#[command(flatten)]`, and
//! `#[serde(flatten)]` where `--config` files are read: the keys are the
//! flags' names). What an output file holds differs by command: a command
//! says so by setting the flag's help with
//! `#[command(mut_arg("csv", |a| a.help("…")))]`, the flag itself (name,
//! value, config key) stays the one declared here.

use std::path::PathBuf;

use serde::Deserialize;
use snakephase::gpu::Backend;

use super::config::impl_merge;
use super::parse::{with_default, BackendArg};

/// The backend used when neither `--backend` nor `WGPU_BACKEND` names one.
pub(crate) const BACKEND: BackendArg = BackendArg::Auto;

/// `--backend`: the GPU backend of the computation and of the figures.
#[derive(Debug, Clone, Copy, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct GpuArgs {
    #[arg(long, env = "WGPU_BACKEND", value_enum, ignore_case = true, help = with_default(
        "GPU backend; WGPU_BACKEND when not given", "auto"))]
    pub(crate) backend: Option<BackendArg>,
}

impl_merge!(GpuArgs { opt: backend; });

impl GpuArgs {
    /// The backend asked for, else [`BACKEND`].
    pub(crate) fn arg(self) -> BackendArg {
        self.backend.unwrap_or(BACKEND)
    }

    /// The backend of the GPU context.
    pub(crate) fn backend(self) -> Backend {
        self.arg().into()
    }
}

/// `--timing`: stage times on standard error.
#[derive(Debug, Clone, Copy, Default, clap::Args, Deserialize)]
#[group(skip)]
#[serde(default)]
pub(crate) struct TimingArgs {
    /// Print the time of each stage on standard error.
    #[arg(long)]
    #[serde(skip)]
    pub(crate) timing: bool,
}

/// A flag only: a config file never sets it.
impl super::config::Merge for TimingArgs {
    fn merge(self, _file: Self) -> Self {
        self
    }
}

/// Declares a group of one output file `--$flag FILE`, its config key
/// `$flag`, read as `.path`.
macro_rules! output_arg {
    ($(#[$doc:meta])* $name:ident, $flag:literal, $help:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Default, clap::Args, Deserialize)]
        #[group(skip)]
        #[serde(default)]
        pub(crate) struct $name {
            #[arg(id = $flag, long = $flag, value_name = "FILE", help = $help)]
            #[serde(rename = $flag)]
            pub(crate) path: Option<PathBuf>,
        }

        impl_merge!($name { opt: path; });
    };
}

output_arg!(
    /// `--csv FILE`.
    CsvOut,
    "csv",
    "CSV output"
);
output_arg!(
    /// `--json FILE`.
    JsonOut,
    "json",
    "JSON output"
);
output_arg!(
    /// `--npy FILE`.
    NpyOut,
    "npy",
    "NumPy .npy output"
);
output_arg!(
    /// `--png FILE`.
    PngOut,
    "png",
    "Figure as PNG"
);
output_arg!(
    /// `--svg FILE`.
    SvgOut,
    "svg",
    "Figure as SVG"
);
output_arg!(
    /// `--gif FILE`.
    GifOut,
    "gif",
    "Animation as GIF"
);

/// `--png`, `--svg` and `--backend` of a command that draws one figure
/// (`orbit`, `balance`, `sweep`): the command sets `png`'s help to say
/// what the figure shows.
#[derive(Debug, Clone, Default, clap::Args)]
#[group(skip)]
#[command(mut_arg("svg", |a| a.help("The same figure as SVG")))]
pub(crate) struct FigureArgs {
    /// The figure as PNG.
    #[command(flatten)]
    pub(crate) png: PngOut,
    /// The figure as SVG.
    #[command(flatten)]
    pub(crate) svg: SvgOut,
    /// GPU backend of the figure.
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
}

impl FigureArgs {
    /// The job's figure files.
    #[must_use]
    pub(crate) fn files(&self) -> crate::jobs::figure_files::FigureFiles {
        crate::jobs::figure_files::FigureFiles {
            png: self.png.path.clone(),
            svg: self.svg.path.clone(),
            backend: self.gpu.backend(),
        }
    }
}
