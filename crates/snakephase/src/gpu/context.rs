//! The headless GPU context: instance, adapter, device and queue, with no
//! window. Nothing else in snakephase creates devices.

use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::mpsc;
use std::sync::{Arc, Mutex, PoisonError};

use thiserror::Error;

/// Which wgpu backend to ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// Vulkan (lavapipe on a machine without a GPU).
    Vulkan,
    /// OpenGL through EGL (llvmpipe on a machine without a GPU).
    Gl,
    /// Whatever `WGPU_BACKEND` says, else any backend wgpu finds.
    #[default]
    Auto,
}

impl Backend {
    /// Parses `vulkan`, `gl` or `auto`.
    ///
    /// # Errors
    /// A message naming the accepted values.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "vulkan" | "vk" => Ok(Self::Vulkan),
            "gl" | "gles" | "opengl" => Ok(Self::Gl),
            "auto" => Ok(Self::Auto),
            other => Err(format!(
                "unknown backend '{other}' (expected vulkan, gl or auto)"
            )),
        }
    }

    /// The backends to try, in order. `Auto` honours `WGPU_BACKEND`; without
    /// it, Vulkan first and GL only when no Vulkan adapter exists (opening
    /// both at once costs start-up time and makes Mesa's EGL probe print
    /// warnings on machines where Vulkan alone would do).
    fn attempts(self) -> Vec<wgpu::Backends> {
        match self {
            Self::Vulkan => vec![wgpu::Backends::VULKAN],
            Self::Gl => vec![wgpu::Backends::GL],
            Self::Auto => match wgpu::Backends::from_env() {
                Some(b) => vec![b],
                None => vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
            },
        }
    }
}

/// Points the window-system probes at a runtime folder when the environment
/// names none: without `XDG_RUNTIME_DIR`, Mesa's drivers (the Vulkan WSI
/// and EGL alike) print `error: XDG_RUNTIME_DIR is invalid` on every
/// start-up of a headless instance, although computing and rendering work.
fn prepare_environment() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // Set before the GL instance exists, from the thread creating it.
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
}

/// A short human name of an adapter: `lavapipe (Vulkan)` and `llvmpipe (GL)`
/// for Mesa's software drivers (lavapipe calls itself "llvmpipe" too), else
/// the adapter's own name and its backend.
#[must_use]
pub(crate) fn adapter_label(info: &wgpu::AdapterInfo) -> String {
    let backend = match info.backend {
        wgpu::Backend::Vulkan => "Vulkan",
        wgpu::Backend::Gl => "GL",
        wgpu::Backend::Metal => "Metal",
        wgpu::Backend::Dx12 => "DX12",
        wgpu::Backend::BrowserWebGpu => "WebGPU",
        wgpu::Backend::Noop => "no-op",
    };
    let software = info.name.to_ascii_lowercase().contains("llvmpipe");
    match (software, info.backend) {
        (true, wgpu::Backend::Vulkan) => "lavapipe (Vulkan)".to_string(),
        (true, wgpu::Backend::Gl) => "llvmpipe (GL)".to_string(),
        _ => format!("{} ({backend})", info.name),
    }
}

/// What one adapter offers, as `snakephase info` reports it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterReport {
    /// `adapter_label`.
    pub label: String,
    /// The adapter's own name.
    pub name: String,
    /// The wgpu backend.
    pub backend: String,
    /// Discrete, integrated, CPU, ….
    pub device_type: String,
    /// Driver name and version.
    pub driver: String,
    /// Whether f64 shaders run (SHADER_F64).
    pub shader_f64: bool,
    /// Largest 2-D texture side, px.
    pub max_texture_dimension_2d: u32,
    /// Largest storage-buffer binding, bytes.
    pub max_storage_buffer_binding_size: u64,
    /// Largest buffer, bytes.
    pub max_buffer_size: u64,
}

/// Every adapter found on Vulkan and on GL (each asked separately, so a
/// missing driver on one does not hide the other).
#[must_use]
pub fn enumerate_adapters() -> Vec<AdapterReport> {
    let mut out = Vec::new();
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        for adapter in pollster::block_on(instance_for(backends).enumerate_adapters(backends)) {
            let info = adapter.get_info();
            let limits = adapter.limits();
            out.push(AdapterReport {
                label: adapter_label(&info),
                name: info.name.clone(),
                backend: format!("{:?}", info.backend),
                device_type: format!("{:?}", info.device_type),
                driver: format!("{} {}", info.driver, info.driver_info)
                    .trim()
                    .to_string(),
                shader_f64: adapter.features().contains(wgpu::Features::SHADER_F64),
                max_texture_dimension_2d: limits.max_texture_dimension_2d,
                max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
                max_buffer_size: limits.max_buffer_size,
            });
        }
    }
    out
}

fn instance_for(backends: wgpu::Backends) -> wgpu::Instance {
    prepare_environment();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    wgpu::Instance::new(desc)
}

fn request_adapter(backends: wgpu::Backends) -> Result<wgpu::Adapter, String> {
    let instance = instance_for(backends);
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference:
            wgpu::PowerPreference::from_env().unwrap_or(wgpu::PowerPreference::HighPerformance),
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
    .map_err(|e| e.to_string())
}

/// Errors of the GPU layer.
#[derive(Debug, Error)]
pub enum GpuError {
    /// No adapter for the requested backend.
    #[error(
        "no GPU adapter found for backend {backend:?}: install a Vulkan driver (on Debian: \
         apt-get install mesa-vulkan-drivers) or try --backend gl ({detail})"
    )]
    NoAdapter {
        /// The backend asked for.
        backend: Backend,
        /// wgpu's reason.
        detail: String,
    },
    /// The device could not be created.
    #[error("could not create a GPU device on {adapter}: {detail}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// wgpu's reason.
        detail: String,
    },
    /// f64 was asked for but the adapter lacks SHADER_F64.
    #[error(
        "--precision f64 needs an adapter with SHADER_F64, and {adapter} has none \
         (lavapipe through --backend vulkan has it; llvmpipe/GL does not)"
    )]
    NoF64 {
        /// Adapter name.
        adapter: String,
    },
    /// A GPU operation failed (validation, out of memory, lost device).
    #[error("GPU error: {0}")]
    Operation(String),
}

/// Headless instance, adapter, device and queue.
#[derive(Debug)]
pub struct Context {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's description.
    pub info: wgpu::AdapterInfo,
    /// Limits the device was created with.
    pub limits: wgpu::Limits,
    has_f64: bool,
    /// What the layers above build once per device (the figure render
    /// pass, say), one value per type: [`Self::cached`].
    cache: Mutex<HashMap<TypeId, Arc<dyn Any + Send + Sync>>>,
}

impl Context {
    /// The value of type `T` kept for this device, built by `build` on the
    /// first call (a pipeline compiled once and reused by every later
    /// call: the figure render pass keeps itself here). Two threads asking
    /// at once may both build; one value is kept.
    pub fn cached<T: Any + Send + Sync>(&self, build: impl FnOnce(&Self) -> T) -> Arc<T> {
        let key = TypeId::of::<T>();
        let lock = || self.cache.lock().unwrap_or_else(PoisonError::into_inner);
        let found = lock().get(&key).cloned();
        let value = match found {
            Some(v) => v,
            // Built without the lock, so other types' builds go on meanwhile.
            None => {
                let built: Arc<dyn Any + Send + Sync> = Arc::new(build(self));
                lock().entry(key).or_insert(built).clone()
            }
        };
        match value.downcast::<T>() {
            Ok(v) => v,
            Err(_) => unreachable!("the cache is keyed by the value's type"),
        }
    }

    /// Creates a context on `backend`. SHADER_F64 is enabled whenever the
    /// adapter offers it.
    ///
    /// # Errors
    /// [`GpuError::NoAdapter`] or [`GpuError::Device`].
    pub fn new(backend: Backend) -> Result<Self, GpuError> {
        let mut failures = Vec::new();
        let mut found = None;
        for backends in backend.attempts() {
            match request_adapter(backends) {
                Ok(a) => {
                    found = Some(a);
                    break;
                }
                Err(e) => failures.push(e),
            }
        }
        let adapter = found.ok_or_else(|| GpuError::NoAdapter {
            backend,
            detail: failures.join("; "),
        })?;
        let info = adapter.get_info();
        let has_f64 = adapter.features().contains(wgpu::Features::SHADER_F64);
        let mut required_features = wgpu::Features::empty();
        if has_f64 {
            required_features |= wgpu::Features::SHADER_F64;
        }
        // Ask for what the adapter has: software adapters allow large
        // storage buffers, and the tiling below sizes itself to these.
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("snakephase"),
            required_features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Device {
            adapter: info.name.clone(),
            detail: e.to_string(),
        })?;
        Ok(Self {
            device,
            queue,
            info,
            limits,
            has_f64,
            cache: Mutex::default(),
        })
    }

    /// Whether f64 shaders can run here.
    #[must_use]
    pub fn has_f64(&self) -> bool {
        self.has_f64
    }

    /// The adapter's short name ([`adapter_label`]): `lavapipe (Vulkan)`,
    /// `llvmpipe (GL)` or the hardware name.
    #[must_use]
    pub(crate) fn label(&self) -> String {
        adapter_label(&self.info)
    }

    /// The provenance of what this context computes or draws: the build's
    /// version and commit, the adapter (`Self::label`), its backend and
    /// driver.
    #[must_use]
    pub fn provenance(&self) -> crate::export::Provenance {
        let driver = format!("{} {}", self.info.driver, self.info.driver_info);
        crate::export::Provenance {
            adapter: Some(self.label()),
            backend: Some(format!("{:?}", self.info.backend)),
            driver: Some(driver.trim().to_string()).filter(|d| !d.is_empty()),
            ..crate::export::Provenance::build()
        }
    }

    /// One line naming the adapter, backend and driver, for `--verbose`.
    #[must_use]
    pub fn describe(&self) -> String {
        format!(
            "adapter: {} [{}, {:?}, driver {} {}], SHADER_F64: {}",
            self.label(),
            self.info.name,
            self.info.device_type,
            self.info.driver,
            self.info.driver_info,
            if self.has_f64 { "yes" } else { "no" }
        )
    }

    /// Maps the first `len` bytes of a MAP_READ buffer and copies them out.
    ///
    /// # Errors
    /// [`GpuError::Operation`] if mapping fails or the device is lost.
    pub(crate) fn map_and_read_range(
        &self,
        staging: &wgpu::Buffer,
        len: u64,
    ) -> Result<Vec<u8>, GpuError> {
        let slice = staging.slice(..len);
        let (tx, rx) = mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            // The receiver lives until recv() below returns.
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Operation(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Operation(e.to_string()))?
            .map_err(|e| GpuError::Operation(e.to_string()))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| GpuError::Operation(e.to_string()))?
            .to_vec();
        staging.unmap();
        Ok(data)
    }
}
