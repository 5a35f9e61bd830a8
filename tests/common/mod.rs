//! Shared code of the integration tests.

pub mod cli;
pub mod golden;
pub mod inputs;
pub mod run;

/// The backends the GPU tests run on: `SNAKEPHASE_TEST_BACKENDS` (comma
/// separated, e.g. `vulkan,gl`), default both software adapters.
pub fn test_backends() -> Vec<snakephase::gpu::Backend> {
    use snakephase::gpu::Backend;
    std::env::var("SNAKEPHASE_TEST_BACKENDS")
        .ok()
        .map(|s| {
            s.split(',')
                .filter_map(|b| Backend::parse(b.trim()).ok())
                .collect()
        })
        .unwrap_or_else(|| vec![Backend::Vulkan, Backend::Gl])
}
