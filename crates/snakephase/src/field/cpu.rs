//! CPU reference evaluator (f64, rayon): the twin that the GPU field pass is
//! tested against. Same per-point algorithm as `shaders/field_pass.wgsl`: the
//! general constraint solve of `model::kinematics` with dual numbers.

use rayon::prelude::*;

use super::{Arctan, Component, Field, FieldError, ShapeGrid, Values};
use crate::model::{Connection, ConnectionCurl, ConnectionWork, CurlWork, ModelError};

/// The buffers of a task's solves, reused from one point to the next.
#[derive(Default)]
struct Works {
    connection: ConnectionWork,
    curl: CurlWork,
}

/// The solves of one configuration, each made once, when first needed: the
/// connection for A, J and det, the curl solve for dA, d(A)_total and dJ.
/// A component reads the same solve whatever else is evaluated with it.
struct Solves<'a> {
    grid: &'a ShapeGrid,
    b_rad: &'a [f64],
    works: &'a mut Works,
    connection: Option<Result<(), ModelError>>,
    curl: Option<bool>,
}

impl<'a> Solves<'a> {
    fn new(grid: &'a ShapeGrid, b_rad: &'a [f64], works: &'a mut Works) -> Self {
        Self {
            grid,
            b_rad,
            works,
            connection: None,
            curl: None,
        }
    }

    fn connection(&mut self) -> Result<&Connection, ModelError> {
        let (g, b) = (self.grid, self.b_rad);
        let work = &mut self.works.connection;
        let solved = self
            .connection
            .get_or_insert_with(|| g.snake.connection_with(g.commanded, b, work).map(|_| ()));
        match solved {
            Ok(()) => Ok(self.works.connection.last_connection()),
            Err(e) => Err(e.clone()),
        }
    }

    fn curl(&mut self) -> Option<&ConnectionCurl> {
        let (g, b) = (self.grid, self.b_rad);
        let work = &mut self.works.curl;
        let solved = *self
            .curl
            .get_or_insert_with(|| g.snake.connection_curl_with(g.commanded, b, work).is_ok());
        solved.then(|| self.works.curl.last_curl())
    }

    /// `component` here; `None` where singular or not finite.
    fn value(&mut self, component: Component) -> Option<[f64; 2]> {
        let out = match component {
            Component::A(r) => self.connection().ok()?.neg_a[r.index()],
            Component::DA(r) => [self.curl()?.d_neg_a[r.index()], 0.0],
            Component::TotalDA(r) => [self.curl()?.total_curl()[r.index()], 0.0],
            Component::J(j) => {
                let c = self.connection().ok()?;
                let p = c.passive.iter().position(|&p| p == j.index())?;
                c.jac[p]
            }
            Component::DJ(j) => {
                let c = self.curl()?;
                let p = c.connection.passive.iter().position(|&p| p == j.index())?;
                [c.d_jac[p], 0.0]
            }
            Component::Det => match self.connection() {
                Ok(c) => [c.det_normalized, 0.0],
                // det is meaningful at singular points too: report it.
                Err(ModelError::Singular { det_normalized }) => [det_normalized, 0.0],
                Err(_) => return None,
            },
        };
        let n = component.channels();
        out[..n].iter().all(|v| v.is_finite()).then_some(out)
    }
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
    // One component in, one field out.
    let mut fields = evaluate_many(grid, &[component], arctan)?;
    Ok(fields.swap_remove(0))
}

/// [`evaluate`] for several components of one grid, each point's solves
/// made once for all of them (the values are those of separate
/// [`evaluate`] calls, bit for bit).
///
/// # Errors
/// As [`evaluate`], for the first component that fails.
pub fn evaluate_many(
    grid: &ShapeGrid,
    components: &[Component],
    arctan: Option<Arctan>,
) -> Result<Vec<Field>, FieldError> {
    for &c in components {
        grid.check_component(c)?;
    }
    let (nx, ny) = (grid.x.n, grid.y.n);
    let chs: Vec<usize> = components.iter().map(|c| c.channels()).collect();
    let mut values: Vec<Vec<f64>> = chs.iter().map(|ch| vec![0.0f64; nx * ny * ch]).collect();
    let mut valid: Vec<Vec<bool>> = components.iter().map(|_| vec![false; nx * ny]).collect();
    // Grid rows in parallel, each row of every output written by one task.
    let mut rows: Vec<Vec<(&mut [f64], &mut [bool])>> = (0..ny).map(|_| Vec::new()).collect();
    for ((v, m), &ch) in values.iter_mut().zip(&mut valid).zip(&chs) {
        for (row, pair) in rows
            .iter_mut()
            .zip(v.chunks_mut(nx * ch).zip(m.chunks_mut(nx)))
        {
            row.push(pair);
        }
    }
    rows.par_iter_mut()
        .enumerate()
        .for_each_init(Works::default, |works, (iy, outs)| {
            for ix in 0..nx {
                let b = grid.angles_at(ix, iy);
                let mut solves = Solves::new(grid, &b, works);
                for ((vrow, mrow), (&c, &ch)) in outs.iter_mut().zip(components.iter().zip(&chs)) {
                    if let Some(v) = solves.value(c) {
                        for k in 0..ch {
                            vrow[ix * ch + k] = arctan.map_or(v[k], |a| a.apply(v[k]));
                        }
                        mrow[ix] = true;
                    }
                }
            }
        });
    drop(rows);
    Ok(components
        .iter()
        .zip(values.into_iter().zip(valid))
        .map(|(&component, (values, valid))| Field {
            grid: grid.clone(),
            component,
            arctan,
            values: Values::F64(values),
            valid,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Axis, Slice};
    use crate::model::{Commanded, Joint, Snake};

    /// Components evaluated together are those evaluated one by one, bit
    /// for bit, masks included: over a grid that crosses singular
    /// configurations, with a passive joint sliced away from 0, with and
    /// without display scaling.
    #[test]
    fn many_components_are_each_alone() {
        let snake = Snake::new(4, 1.0).unwrap();
        let cmd = Commanded::new(&snake, 1, 2).unwrap();
        let axis = Axis::new(-2.5, 2.5, 23).unwrap();
        let grid = ShapeGrid::new(snake, cmd, axis, axis)
            .with_slice(Joint::new(3).unwrap(), Slice::constant(0.4))
            .unwrap();
        let names = ["dA_theta", "A_x", "det", "J_3", "DA_y", "dJ_3", "A_theta"];
        let comps: Vec<Component> = names.iter().map(|n| Component::parse(n).unwrap()).collect();
        for arctan in [None, Some(Arctan(10.0))] {
            let many = evaluate_many(&grid, &comps, arctan).unwrap();
            assert_eq!(many.len(), comps.len());
            for (f, &c) in many.iter().zip(&comps) {
                let one = evaluate(&grid, c, arctan).unwrap();
                assert_eq!(f.component, c);
                assert_eq!(f.valid, one.valid, "{c:?}");
                match (&f.values, &one.values) {
                    (Values::F64(a), Values::F64(b)) => {
                        assert!(
                            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
                            "{c:?}"
                        );
                    }
                    _ => panic!("f64 values expected"),
                }
            }
            assert!(
                many[2].valid.iter().all(|&v| v),
                "det is reported everywhere"
            );
            assert!(
                many[0].valid.iter().any(|&v| !v),
                "the grid crosses a singularity"
            );
        }
    }
}
