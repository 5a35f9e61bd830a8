//! Fig 4 of Dear et al., IJRR 2020, as a figure of this library: the height
//! functions dA_x and dA_θ of the 3-link robot (arctan-scaled for display,
//! contours, colour bars) with a gait loop drawn over them, rendered
//! headless by the wgpu figure pass and written as `fig4.png` (and as SVG,
//! vector lines and real text, `fig4.svg`).
//!
//! `cargo run --release -p snakephase --example figure`

use std::f64::consts::PI;

use snakephase::field::{cpu, Arctan, Axis, BodyRow, Component, ShapeGrid};
use snakephase::gpu::{Backend, Context};
use snakephase::model::{Commanded, Snake};
use snakephase::plots::fields::{field_figure, sinusoid_loop, FieldPanelOptions};
use snakephase::render;

fn main() -> anyhow::Result<()> {
    let snake = Snake::new(3, 1.0)?;
    let cmd = Commanded::new(&snake, 1, 2)?;
    let axis = Axis::new(-2.5, 2.5, 256)?;
    let grid = ShapeGrid::new(snake, cmd, axis, axis);
    let fields = [BodyRow::X, BodyRow::Theta]
        .map(|row| cpu::evaluate(&grid, Component::DA(row), Some(Arctan(10.0))))
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let options = FieldPanelOptions {
        contours: 7,
        quiver: false,
        // α1 = 0.3 + sin t, α2 = −0.3 + sin(t + π/2).
        gait_loop: Some(sinusoid_loop(0.3, 1.0, -0.3, 1.0, PI / 2.0, 200)),
        colormap: None,
    };
    let figure = field_figure(&fields, &options);
    let ctx = Context::new(Backend::Auto)?;
    std::fs::write("fig4.png", render::render_png(&ctx, &figure)?)?;
    std::fs::write("fig4.svg", render::svg::to_svg(&figure))?;
    println!("wrote fig4.png and fig4.svg, rendered on {}", ctx.info.name);
    Ok(())
}
