//! The figure files of a command that draws one figure (`orbit`,
//! `balance`, `sweep`): a PNG rendered on the GPU and an SVG of the same
//! figure, each planned before any work and staged with the command's
//! other files.

use std::path::PathBuf;

use anyhow::Result;

use snakephase::export::{self, OutputError, OutputKind, OutputSet};
use snakephase::figure::Figure;
use snakephase::gpu::{Backend, Context};

/// Where a command's figure goes.
#[derive(Debug, Clone, Default)]
pub(crate) struct FigureFiles {
    /// PNG target, if any.
    pub(crate) png: Option<PathBuf>,
    /// SVG target, if any.
    pub(crate) svg: Option<PathBuf>,
    /// GPU backend of the PNG.
    pub(crate) backend: Backend,
}

impl FigureFiles {
    /// Whether a figure is asked for.
    #[must_use]
    pub(crate) fn any(&self) -> bool {
        self.png.is_some() || self.svg.is_some()
    }

    /// Plans the figure's files in `set`.
    ///
    /// # Errors
    /// [`OutputError`] for a bad or repeated path.
    pub(crate) fn plan(&self, set: &mut OutputSet) -> Result<(), OutputError> {
        if let Some(p) = &self.png {
            set.plan(p, OutputKind::new("--png", "png"))?;
        }
        if let Some(p) = &self.svg {
            set.plan(p, OutputKind::new("--svg", "svg"))?;
        }
        Ok(())
    }

    /// Builds the figure (only when one is asked for) and stages its files,
    /// the command line in their metadata.
    ///
    /// # Errors
    /// No adapter for the backend; render and encoding failures.
    pub(crate) fn stage(&self, set: &mut OutputSet, figure: impl FnOnce() -> Figure) -> Result<()> {
        if !self.any() {
            return Ok(());
        }
        let fig = figure().meta("Comment", export::command_line());
        let mut provenance = None;
        if let Some(p) = &self.png {
            let ctx = Context::new(self.backend)?;
            set.stage(p, &snakephase::render::render_png(&ctx, &fig)?)?;
            provenance = Some(ctx.provenance());
        }
        if let Some(p) = &self.svg {
            let provenance = provenance.unwrap_or_else(export::Provenance::build);
            set.stage(
                p,
                snakephase::render::svg::to_svg_with(&fig, &provenance).as_bytes(),
            )?;
        }
        Ok(())
    }
}
