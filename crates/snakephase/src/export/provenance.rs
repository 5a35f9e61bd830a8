//! Where a result came from: the snakephase version and git commit it was
//! built from, the GPU adapter, backend and driver that computed or drew
//! it, and the numeric precision. Written into PNG text chunks, SVG
//! metadata, the figure gallery and JSON summaries.

use serde_json::{json, Value};

use crate::field::{Field, Values};

/// The git commit the binary was built from (`git rev-parse HEAD` at build
/// time), when it was built from a checkout.
pub const BUILD_COMMIT: Option<&str> = option_env!("SNAKEPHASE_GIT_COMMIT");

/// Provenance of one result. Fields that do not apply (no GPU was used,
/// no field was computed, built outside a checkout) are `None`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Provenance {
    /// The snakephase version (`CARGO_PKG_VERSION`).
    pub version: String,
    /// The git commit of the build ([`BUILD_COMMIT`]).
    pub commit: Option<String>,
    /// The adapter's short name: `lavapipe (Vulkan)`, `llvmpipe (GL)` or
    /// the hardware name with its backend.
    pub adapter: Option<String>,
    /// The wgpu backend, e.g. `Vulkan`, `Gl`.
    pub backend: Option<String>,
    /// Driver name and version as the adapter reports them.
    pub driver: Option<String>,
    /// Numeric precision of the computed values: `f32` or `f64`.
    pub precision: Option<String>,
}

impl Provenance {
    /// The build's provenance: version and commit, nothing else.
    #[must_use]
    pub fn build() -> Self {
        Self {
            version: env!("CARGO_PKG_VERSION").to_string(),
            commit: BUILD_COMMIT.map(str::to_string),
            adapter: None,
            backend: None,
            driver: None,
            precision: None,
        }
    }

    /// With the numeric precision (`f32`, `f64`).
    #[must_use]
    pub fn with_precision(mut self, precision: Option<&str>) -> Self {
        self.precision = precision.map(str::to_string);
        self
    }

    /// As (key, value) pairs for PNG text chunks and SVG metadata, in a
    /// fixed order: `snakephase-version`, `snakephase-commit`, `adapter`,
    /// `backend`, `driver`, `precision`; absent values are left out.
    #[must_use]
    pub fn metadata_pairs(&self) -> Vec<(String, String)> {
        let mut v = vec![("snakephase-version".to_string(), self.version.clone())];
        for (k, x) in [
            ("snakephase-commit", &self.commit),
            ("adapter", &self.adapter),
            ("backend", &self.backend),
            ("driver", &self.driver),
            ("precision", &self.precision),
        ] {
            if let Some(x) = x {
                v.push((k.to_string(), x.clone()));
            }
        }
        v
    }

    /// As a JSON object with the keys of [`Self::metadata_pairs`] (`version`,
    /// `commit`, …); absent values are left out.
    #[must_use]
    pub fn to_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for (k, v) in self.metadata_pairs() {
            let k = k.strip_prefix("snakephase-").unwrap_or(&k).to_string();
            m.insert(k, json!(v));
        }
        Value::Object(m)
    }
}

/// The precision of computed fields, `f32` or `f64` (that of the first).
#[must_use]
pub fn precision_of(fields: &[Field]) -> Option<&'static str> {
    fields.first().map(|f| match f.values {
        Values::F32(_) => "f32",
        Values::F64(_) => "f64",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_leave_out_what_is_absent() {
        let mut p = Provenance::build().with_precision(Some("f32"));
        p.commit = None;
        let keys: Vec<String> = p.metadata_pairs().into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["snakephase-version", "precision"]);
        assert_eq!(p.to_json()["precision"], "f32");
        assert!(p.to_json().get("adapter").is_none());
    }
}
