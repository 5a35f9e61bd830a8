//! Writing results: every file goes to a temporary name beside its target
//! and is renamed into place, so a failed run never leaves a half-written
//! file. PNGs carry the command line and version in text chunks.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};

/// Writes `bytes` to `path` atomically (temporary file + rename), creating
/// the parent folder. Readers never see a half-written file and a failed
/// run leaves none behind. The data is not fsynced: durability across a
/// power loss is not what figure and data outputs need, and an fsync per
/// file cost ~100 ms here, a quarter of a whole `field` run.
///
/// # Errors
/// Any I/O failure, with the path in the message.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create folder {}", dir.display()))?;
    }
    let tmp = temp_path(path);
    let res = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.with_context(|| format!("cannot write {}", path.display()))
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// The command line that made this run, for provenance chunks.
#[must_use]
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Encodes RGBA8 pixels as a PNG with `Software`, `snakephase-version` and the
/// given extra text chunks (`Comment` usually holds the command line).
///
/// # Errors
/// Encoder failures.
pub fn encode_png(
    width: u32,
    height: u32,
    rgba: &[u8],
    text: &[(&str, String)],
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.add_text_chunk(
            "Software".into(),
            format!("snakephase {}", env!("CARGO_PKG_VERSION")),
        )?;
        for (k, v) in text {
            enc.add_itxt_chunk((*k).to_string(), v.clone())?;
        }
        let mut w = enc.write_header()?;
        w.write_image_data(rgba)?;
        w.finish()?;
    }
    Ok(out)
}

/// A `.npy` file (NumPy format 1.0, little endian, C order) of `shape`.
///
/// # Errors
/// Encoder failures.
pub fn encode_npy<T: npyz::Serialize + npyz::AutoSerialize + Copy>(
    shape: &[u64],
    data: &[T],
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        use npyz::WriterBuilder;
        let mut w = npyz::WriteOptions::<T>::new()
            .default_dtype()
            .shape(shape)
            .writer(&mut out)
            .begin_nd()?;
        w.extend(data.iter().copied())?;
        w.finish()?;
    }
    Ok(out)
}
