//! `snakephase info`: the GPU adapters found on each backend, what they
//! offer that snakephase uses, and where shaders are cached.

use anyhow::Result;
use snakephase::gpu;

/// Arguments of `snakephase info`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Print the report as JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Where Mesa caches compiled shaders (`MESA_SHADER_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/mesa_shader_cache`, else `~/.cache/mesa_shader_cache`).
fn shader_cache() -> String {
    if std::env::var("MESA_SHADER_CACHE_DISABLE").is_ok_and(|v| v == "true" || v == "1") {
        return "disabled (MESA_SHADER_CACHE_DISABLE)".into();
    }
    if let Some(d) = std::env::var_os("MESA_SHADER_CACHE_DIR") {
        return std::path::PathBuf::from(d).display().to_string();
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".cache")));
    base.map_or_else(
        || "unknown (no HOME)".into(),
        |b| b.join("mesa_shader_cache").display().to_string(),
    )
}

/// Runs `snakephase info`.
///
/// # Errors
/// JSON encoding failures only: a machine without adapters is reported,
/// not an error.
pub(crate) fn run(a: Args) -> Result<()> {
    let adapters = gpu::enumerate_adapters();
    let cache = shader_cache();
    if a.json {
        let v = serde_json::json!({
            "version": env!("CARGO_PKG_VERSION"),
            "adapters": adapters,
            "shader_cache": cache,
        });
        outln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    outln!("snakephase {}", env!("CARGO_PKG_VERSION"));
    if adapters.is_empty() {
        outln!("no GPU adapter found (on Debian: apt-get install mesa-vulkan-drivers)");
    }
    for r in &adapters {
        outln!("{}", r.label);
        outln!("  name            {}", r.name);
        outln!("  backend         {} ({})", r.backend, r.device_type);
        outln!("  driver          {}", r.driver);
        outln!(
            "  SHADER_F64      {}",
            if r.shader_f64 {
                "yes (--precision f64)"
            } else {
                "no (f32 only)"
            }
        );
        outln!("  max texture     {} px", r.max_texture_dimension_2d);
        outln!(
            "  storage binding {} MiB",
            r.max_storage_buffer_binding_size >> 20
        );
        outln!("  max buffer      {} MiB", r.max_buffer_size >> 20);
    }
    outln!("shader cache      {cache}");
    Ok(())
}
