//! Where fields are evaluated: the CPU reference (f64, all cores) or a GPU
//! field pass (one pass reused for every component, tiled to a memory
//! budget). The field command, the run figures and the figure catalogue
//! all evaluate their maps through [`FieldJob`].

use std::time::Instant;

use anyhow::Result;

use crate::field::{self, Arctan, Component, Field, FieldError, Precision, ShapeGrid};
use crate::gpu::{self, Context};
use crate::report::{InputError, Stages};

/// Where a field is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// CPU reference, f64, all cores.
    Cpu,
    /// GPU compute pass at this precision.
    Gpu(Precision),
}

/// What to evaluate: components over a grid.
#[derive(Debug, Clone)]
pub struct FieldJob {
    /// The grid of commanded angles (rad) and the slice of the others.
    pub grid: ShapeGrid,
    /// Components, in order.
    pub components: Vec<Component>,
    /// Display scaling v -> atan(k v)/k, if any.
    pub arctan: Option<Arctan>,
    /// CPU or GPU.
    pub engine: Engine,
    /// GPU memory budget of one dispatch, bytes; larger grids run in tiles.
    pub budget_bytes: u64,
}

impl FieldJob {
    /// A GPU job with no display scaling.
    #[must_use]
    pub fn gpu(
        grid: ShapeGrid,
        components: Vec<Component>,
        precision: Precision,
        budget_bytes: u64,
    ) -> Self {
        Self {
            grid,
            components,
            arctan: None,
            engine: Engine::Gpu(precision),
            budget_bytes,
        }
    }

    /// Checks that all components (evaluated together, one dispatch) fit
    /// the budget in one dispatch, for runs that refuse to tile. CPU jobs
    /// always fit.
    ///
    /// # Errors
    /// [`FieldError::OverBudget`] when they do not.
    pub fn check_untiled(&self) -> Result<(), FieldError> {
        let Engine::Gpu(precision) = self.engine else {
            return Ok(());
        };
        let need: u64 = self
            .components
            .iter()
            .map(|&c| gpu::field_pass::bytes_needed(self.grid.points(), c, precision))
            .sum();
        if need > self.budget_bytes {
            return Err(FieldError::OverBudget {
                nx: self.grid.x.n,
                ny: self.grid.y.n,
                need_mib: need.div_ceil(1 << 20),
                budget_mib: self.budget_bytes >> 20,
            });
        }
        Ok(())
    }

    /// Evaluates every component on the CPU in f64.
    ///
    /// # Errors
    /// A component the grid cannot give.
    pub fn evaluate_cpu(&self) -> Result<Vec<Field>, FieldError> {
        field::cpu::evaluate_many(&self.grid, &self.components, self.arctan)
    }

    /// Evaluates every component on `ctx` with one field pass at `precision`
    /// (whatever [`Self::engine`] says), in tiles of [`Self::budget_bytes`].
    ///
    /// # Errors
    /// [`InputError`] when f64 is asked of an adapter without it; GPU failures.
    pub fn evaluate_gpu(&self, ctx: &Context, precision: Precision) -> Result<Vec<Field>> {
        self.evaluate_gpu_timed(ctx, precision, &mut Stages::default())
    }

    /// [`Self::evaluate_gpu`], with the pipeline and compute times pushed
    /// onto `stages`.
    ///
    /// # Errors
    /// As [`Self::evaluate_gpu`].
    pub fn evaluate_gpu_timed(
        &self,
        ctx: &Context,
        precision: Precision,
        stages: &mut Stages,
    ) -> Result<Vec<Field>> {
        if precision == Precision::F64 && !ctx.has_f64() {
            return Err(InputError::of(gpu::GpuError::NoF64 {
                adapter: ctx.info.name.clone(),
            }));
        }
        let t = Instant::now();
        let pass = gpu::field_pass::FieldPass::new(ctx, precision, self.grid.snake.links())?;
        stages.push("pipeline", t.elapsed());
        let t = Instant::now();
        let fields = pass.evaluate_many(
            ctx,
            &self.grid,
            &self.components,
            self.arctan,
            self.budget_bytes,
        )?;
        stages.push("compute", t.elapsed());
        Ok(fields)
    }
}
