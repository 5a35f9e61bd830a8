//! The height function dA_x of the 3-link robot (Dear et al., IJRR 2020,
//! Fig 4) over a 256² grid of its commanded joints: evaluated on the GPU
//! when an adapter is there (f64 where the adapter has SHADER_F64), else on
//! the CPU reference, and compared with the CPU reference point by point.
//!
//! `cargo run --release -p snakephase --example field`

use snakephase::engine::FieldJob;
use snakephase::field::{Axis, BodyRow, Component, Precision, ShapeGrid};
use snakephase::gpu::{Backend, Context};
use snakephase::model::{Commanded, Snake};

fn main() -> anyhow::Result<()> {
    let snake = Snake::new(3, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let axis = Axis::new(-2.5, 2.5, 256)?;
    let grid = ShapeGrid::new(snake, cmd, axis, axis);
    let component = Component::DA(BodyRow::X);
    // 256 MiB per dispatch; bigger grids are evaluated in tiles.
    let job = FieldJob::gpu(grid, vec![component], Precision::F64, 256 << 20);

    let cpu = job.evaluate_cpu()?.remove(0);
    let (lo, hi) = cpu.range(0).unwrap_or((f64::NAN, f64::NAN));
    println!(
        "dA_x on the CPU: {:.1} % of the grid valid (the singular line a1 = a2 is masked), range [{lo:.3}, {hi:.3}]",
        100.0 * cpu.valid_fraction()
    );

    match Context::new(Backend::Auto) {
        Ok(ctx) => {
            let precision = if ctx.has_f64() {
                Precision::F64
            } else {
                Precision::F32
            };
            let gpu = job.evaluate_gpu(&ctx, precision)?.remove(0);
            let mut worst: f64 = 0.0;
            for iy in 0..gpu.ny() {
                for ix in 0..gpu.nx() {
                    if let (Some(a), Some(b)) = (gpu.get(ix, iy, 0), cpu.get(ix, iy, 0)) {
                        worst = worst.max((a - b).abs() / b.abs().max(1.0));
                    }
                }
            }
            println!(
                "on {} ({precision:?}): largest difference from the CPU {worst:.2e}",
                ctx.info.name
            );
        }
        Err(e) => println!("no GPU adapter ({e}); the CPU reference is the result"),
    }
    Ok(())
}
