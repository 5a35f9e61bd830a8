//! CPU reference evaluator (f64, rayon): the twin that the GPU field pass is
//! tested against. Same per-point algorithm as `shaders/field_pass.wgsl`: the
//! general constraint solve of `model::kinematics` with dual numbers.

use rayon::prelude::*;

use super::{Arctan, Component, Field, FieldError, ShapeGrid, Values};

/// Evaluates `component` at one configuration; `None` where singular or not
/// finite.
#[must_use]
pub fn evaluate_point(grid: &ShapeGrid, component: Component, b_rad: &[f64]) -> Option<[f64; 2]> {
    let snake = &grid.snake;
    let cmd = grid.commanded;
    let out = match component {
        Component::A(r) => {
            let c = snake.connection(cmd, b_rad).ok()?;
            c.neg_a[r.index()]
        }
        Component::DA(r) => {
            let c = snake.connection_curl(cmd, b_rad).ok()?;
            [c.d_neg_a[r.index()], 0.0]
        }
        Component::TotalDA(r) => {
            let c = snake.connection_curl(cmd, b_rad).ok()?;
            [c.total_curl()[r.index()], 0.0]
        }
        Component::J(j) => {
            let c = snake.connection(cmd, b_rad).ok()?;
            let p = c.passive.iter().position(|&p| p == j.index())?;
            c.jac[p]
        }
        Component::DJ(j) => {
            let c = snake.connection_curl(cmd, b_rad).ok()?;
            let p = c.connection.passive.iter().position(|&p| p == j.index())?;
            [c.d_jac[p], 0.0]
        }
        Component::Det => match snake.connection(cmd, b_rad) {
            Ok(c) => [c.det_normalized, 0.0],
            // det is meaningful at singular points too: report it.
            Err(crate::model::ModelError::Singular { det_normalized }) => [det_normalized, 0.0],
            Err(_) => return None,
        },
    };
    let n = component.channels();
    out[..n].iter().all(|v| v.is_finite()).then_some(out)
}

/// Evaluates `component` over `grid` in f64 on every core.
///
/// # Errors
/// [`FieldError::NotPassive`] when the component needs a passive joint that
/// the grid commands or lacks.
pub fn evaluate(
    grid: &ShapeGrid,
    component: Component,
    arctan: Option<Arctan>,
) -> Result<Field, FieldError> {
    grid.check_component(component)?;
    let (nx, ny, ch) = (grid.x.n, grid.y.n, component.channels());
    let mut values = vec![0.0f64; nx * ny * ch];
    let mut valid = vec![false; nx * ny];
    values
        .par_chunks_mut(nx * ch)
        .zip(valid.par_chunks_mut(nx))
        .enumerate()
        .for_each(|(iy, (vrow, mrow))| {
            for ix in 0..nx {
                let b = grid.angles_at(ix, iy);
                if let Some(v) = evaluate_point(grid, component, &b) {
                    for c in 0..ch {
                        vrow[ix * ch + c] = arctan.map_or(v[c], |k| k.apply(v[c]));
                    }
                    mrow[ix] = true;
                }
            }
        });
    Ok(Field {
        grid: grid.clone(),
        component,
        arctan,
        values: Values::F64(values),
        valid,
    })
}
