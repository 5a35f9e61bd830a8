//! The integration tests, one binary: the library's API (models, fields on
//! the GPU and their CPU twins, simulations, orbits, optimisation, figures
//! and their goldens) and the `snakephase` command line, a module per area.
//! `cargo test --test tests <area>::` runs one area, e.g. `sim_dynamic::`.

mod common;

mod analysis_harmonic_balance;
mod analysis_orbit;
mod analysis_sweep;
mod balance_cli;
mod cli_field;
mod compare_info_cli;
mod field_gpu;
mod figures_cli;
mod gait_cli;
mod gait_stabilizing;
mod lie_bracket;
mod optimize_cli;
mod orbit_cli;
mod reliability_expr;
mod reliability_fuzz;
mod reliability_reproducers;
mod render_api;
mod render_cli;
mod render_golden;
mod serpentine_delta;
mod serpentine_friction;
mod serpentine_linkage;
mod serpentine_pd;
mod sim_dynamic;
mod sim_dynamic_appendix;
mod sim_dynamic_cli;
mod sim_kinematic_analysis;
mod sim_kinematic_cli;
mod sim_kinematic_paper;
mod workbench_field;
mod workbench_run;
