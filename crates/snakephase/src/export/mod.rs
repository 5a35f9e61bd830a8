//! Writing results: every file goes to a temporary file of its own beside
//! its target and is renamed into place with the rest of its run's files
//! ([`OutputSet`]), so a failed run never leaves a half-written file (a
//! device or FIFO target is written through instead). Input files are
//! read through one bounded reader ([`read_input`]). PNGs carry the command line and version in text chunks; arrays are
//! NumPy `.npy`; tables are CSV (through the `csv` crate); summaries JSON.
//!
//! # The trajectory CSV
//!
//! Every [`crate::sim::Trajectory`] written as CSV, by any command or figure,
//! has one schema ([`trajectory_csv`]): header `t,x,y,theta,a1,...,a{m-1}`,
//! then `da1,...,da{m-1}` when the joint rates are asked for; one row per
//! output sample. Units: `t` in s; `x`, `y` (the world position of the body
//! frame, the middle link's centre) in the link-length unit; `theta` and the
//! joint angles `aK` in rad; the rates `daK` in rad/s. Numbers are written
//! with Rust's shortest round-trip formatting (no rounding): the text of
//! `Display`, its digits found by the Żmij algorithm; a command's table is
//! written in pieces of 64 kB ([`write_trajectory_csv`]).
//!
//! Other tables go through [`Table`]: a header row, then rows of cells.

use std::borrow::Cow;
use std::path::Path;

use anyhow::Result;

use crate::field::{Field, Values};
use crate::sim::Trajectory;

mod decimal;
mod inputs;
mod live;
mod memory;
mod outputs;
mod provenance;

pub use inputs::{input_error, note_input, open_input, read_input, BoundedInput, InputFileError};
pub use live::remove_uncommitted;
pub use memory::{check_memory, MemoryError};
pub use outputs::{take_created_folders, OutputError, OutputKind, OutputSet};
pub use provenance::{precision_of, Provenance, BUILD_COMMIT};

/// Whether a CSV cell is a non-finite number as Rust writes one.
fn is_non_finite_cell(cell: &str) -> bool {
    let c = cell.trim().trim_start_matches(['-', '+']);
    c.eq_ignore_ascii_case("nan")
        || c.eq_ignore_ascii_case("inf")
        || c.eq_ignore_ascii_case("infinity")
}

/// Checks every cell of a CSV table (header first) for NaN or infinite
/// numbers; every table and trajectory goes through it before it is
/// written ([`OutputSet::stage`]). A table without an `n` or `N` after its
/// first line has no such cell and is not parsed.
///
/// # Errors
/// [`OutputError::NonFinite`] naming the first such cell's row and column.
pub fn check_finite_csv(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    // Every spelling of a non-finite cell ("NaN", "inf", "infinity", any
    // case) contains an `n`: a table with none after its first line (the
    // header, or part of it) has no such cell and needs no parse.
    let body = bytes
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .map_or(&[][..], |i| &bytes[i + 1..]);
    // In blocks without an early exit, which the compiler vectorises.
    let has_n = body
        .chunks(256)
        .any(|block| block.iter().fold(false, |acc, &b| acc | (b | 0x20 == b'n')));
    if !has_n {
        return Ok(());
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(bytes);
    let header: Vec<String> = reader
        .headers()
        .map(|h| h.iter().map(str::to_string).collect())
        .unwrap_or_default();
    for (i, rec) in reader.records().enumerate() {
        let Ok(rec) = rec else { continue };
        if let Some((j, cell)) = rec.iter().enumerate().find(|(_, c)| is_non_finite_cell(c)) {
            return Err(OutputError::NonFinite {
                path: path.display().to_string(),
                row: i + 1,
                column: header
                    .get(j)
                    .cloned()
                    .unwrap_or_else(|| format!("#{}", j + 1)),
                value: cell.to_string(),
            });
        }
    }
    Ok(())
}

/// Keys whose `null` a summary schema uses for "not defined" rather than
/// for a number: a loop's `bvi`, `cbvi` and `warning`, and every entry of
/// its `stokes` table (`analysis::loops`); a run's per-cycle `bvi`, `cbvi` and
/// `closer` (an estimate not defined for that cycle's loop); a kinematic
/// run's `steady_from_cycle` (never steady); a field sidecar's `scaling`
/// (none) and `adapter` (the CPU engine). Any other `null` is a NaN or
/// infinity that serde_json turned into `null`.
const NULLABLE_KEYS: &[&str] = &[
    "bvi",
    "cbvi",
    "closer",
    "warning",
    "steady_from_cycle",
    "scaling",
    "adapter",
];

/// Keys whose object members may each be `null` (see [`NULLABLE_KEYS`]).
const NULLABLE_TABLES: &[&str] = &["stokes"];

/// Checks a JSON summary for non-finite numbers. JSON has no NaN or
/// infinity and serde_json writes them as `null`, so a `null` anywhere but
/// at the few keys whose schema means "not defined" by it
/// (`NULLABLE_KEYS`, members of `NULLABLE_TABLES`) is refused.
///
/// # Errors
/// [`OutputError::NonFiniteJson`] naming the first such place.
pub(crate) fn check_finite_json(path: &Path, value: &serde_json::Value) -> Result<(), OutputError> {
    fn walk(v: &serde_json::Value, at: &mut Vec<String>, parent_key: &str) -> Option<String> {
        use serde_json::Value;
        match v {
            Value::Null => {
                let key = at.last().map(String::as_str).unwrap_or_default();
                let key = key.trim_start_matches('.');
                let allowed = NULLABLE_KEYS.contains(&key) || NULLABLE_TABLES.contains(&parent_key);
                (!allowed).then(|| at.concat().trim_start_matches('.').to_string())
            }
            Value::Number(n) if n.as_f64().is_some_and(|x| !x.is_finite()) => {
                Some(at.concat().trim_start_matches('.').to_string())
            }
            Value::Array(items) => items.iter().enumerate().find_map(|(i, x)| {
                at.push(format!("[{i}]"));
                let r = walk(x, at, "");
                at.pop();
                r
            }),
            Value::Object(map) => {
                let here = at
                    .last()
                    .map(|k| k.trim_start_matches('.').to_string())
                    .unwrap_or_default();
                map.iter().find_map(|(k, x)| {
                    at.push(format!(".{k}"));
                    let r = walk(x, at, &here);
                    at.pop();
                    r
                })
            }
            _ => None,
        }
    }
    match walk(value, &mut Vec::new(), "") {
        Some(at) => Err(OutputError::NonFiniteJson {
            path: path.display().to_string(),
            at: if at.is_empty() {
                "(document)".into()
            } else {
                at
            },
        }),
        None => Ok(()),
    }
}

/// [`check_finite_json`] on encoded bytes; bytes that are not JSON are
/// not a summary and pass.
///
/// # Errors
/// [`OutputError::NonFiniteJson`].
pub(crate) fn check_finite_json_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    match serde_json::from_slice::<serde_json::Value>(bytes) {
        Ok(v) => check_finite_json(path, &v),
        Err(_) => Ok(()),
    }
}

/// Writes `bytes` to `path` atomically (temporary file + rename), creating
/// the parent folder. Readers never see a half-written file and a failed
/// run leaves none behind. The data is not fsynced: durability across a
/// power loss is not what figure and data outputs need, and an fsync per
/// file would be a large part of a short run (BENCHMARKS.md).
///
/// # Errors
/// Any I/O failure, with the path in the message.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut set = OutputSet::new();
    set.plan(path, OutputKind::any("output"))?;
    set.stage(path, bytes)?;
    set.commit().map(|_| ())
}

/// A number for a message: plain decimals from 1e-4 to 1e6 (`0`, `49`,
/// `0.001`), scientific notation outside (`1e-9`, `2.5e12`), Rust's
/// shortest round-trip digits either way.
#[must_use]
pub fn message_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The command line that made this run, for provenance chunks.
#[must_use]
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Encodes RGBA8 pixels as a PNG with a `Software` text chunk and the given
/// extra text chunks (`Comment` usually holds the command line; the
/// renderer adds [`Provenance::metadata_pairs`]).
///
/// # Errors
/// Encoder failures.
pub fn encode_png(
    width: u32,
    height: u32,
    rgba: &[u8],
    text: &[(&str, String)],
) -> Result<Vec<u8>> {
    encode_png_dpi(width, height, rgba, text, None)
}

/// [`encode_png`] with, when `dpi` is given, a `pHYs` chunk of that
/// resolution (px per inch, stored as px per metre).
///
/// # Errors
/// Encoder failures.
pub(crate) fn encode_png_dpi(
    width: u32,
    height: u32,
    rgba: &[u8],
    text: &[(&str, String)],
    dpi: Option<f32>,
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        // zlib level 3 on unfiltered rows: rendered figures are flat fills
        // (background, frames, text) and smooth heat maps, which deflate
        // matches as repeats better than as filtered residuals, and level 3
        // is several times faster than the default level 6 for slightly
        // larger files, where fdeflate is faster still but doubles them
        // (BENCHMARKS.md, "PNG encoding").
        enc.set_deflate_compression(png::DeflateCompression::Level(3));
        enc.set_filter(png::Filter::NoFilter);
        if let Some(dpi) = dpi.filter(|d| d.is_finite() && *d > 0.0) {
            let ppm = (f64::from(dpi) / 0.0254).round() as u32;
            enc.set_pixel_dims(Some(png::PixelDimensions {
                xppu: ppm,
                yppu: ppm,
                unit: png::Unit::Meter,
            }));
        }
        enc.add_text_chunk(
            "Software".into(),
            format!("snakephase {}", env!("CARGO_PKG_VERSION")),
        )?;
        for (k, v) in text {
            enc.add_itxt_chunk((*k).to_string(), v.clone())?;
        }
        let row_bytes = width as usize * 4;
        if rgba.len() != row_bytes * height as usize {
            anyhow::bail!(
                "{} bytes of pixels for a {width}×{height} RGBA image",
                rgba.len()
            );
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

/// A CSV table: a header, then rows of cells, each written with `Display`
/// (so `f64` keeps Rust's shortest round-trip form). Cells containing a
/// comma, quote or newline are quoted as CSV requires.
pub struct Table {
    writer: csv::Writer<Vec<u8>>,
}

impl Table {
    /// A table with the given column names.
    #[must_use]
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let mut t = Self {
            writer: csv::WriterBuilder::new()
                .flexible(false)
                .from_writer(Vec::new()),
        };
        t.record(header.iter().map(|h| h.as_ref().to_string()));
        t
    }

    /// Appends one row; its length must match the header.
    pub fn row<D: std::fmt::Display>(&mut self, cells: impl IntoIterator<Item = D>) {
        self.record(cells.into_iter().map(|c| c.to_string()));
    }

    fn record(&mut self, cells: impl Iterator<Item = String>) {
        let cells: Vec<String> = cells.collect();
        // Writing to a Vec cannot fail; a row of the wrong length is a bug
        // of the caller, caught in debug builds.
        let res = self.writer.write_record(&cells);
        debug_assert!(res.is_ok(), "CSV row: {res:?}");
    }

    /// The CSV bytes.
    #[must_use]
    pub fn into_bytes(self) -> Vec<u8> {
        self.writer.into_inner().unwrap_or_default()
    }

    /// The CSV text.
    #[must_use]
    pub fn into_string(self) -> String {
        String::from_utf8(self.into_bytes()).unwrap_or_default()
    }
}

/// The column names of a trajectory CSV with `joints` joints (see the module
/// docs): `t,x,y,theta,a1..` and, with `rates`, `da1..`.
#[must_use]
pub fn trajectory_header(joints: usize, rates: bool) -> Vec<String> {
    let mut h: Vec<String> = ["t", "x", "y", "theta"].map(String::from).to_vec();
    h.extend((1..=joints).map(|k| format!("a{k}")));
    if rates {
        h.extend((1..=joints).map(|k| format!("da{k}")));
    }
    h
}

/// A trajectory as CSV, in the one schema of the module docs: `t` (s),
/// `x`, `y` (link lengths), `theta` and `a1..` (rad), and with `rates` the
/// joint rates `da1..` (rad/s). The bytes are those [`Table`] writes (no
/// cell needs quoting), built in one buffer.
#[must_use]
pub fn trajectory_csv(tr: &Trajectory, rates: bool) -> Vec<u8> {
    let cols = 4 + joints_of(tr) * if rates { 2 } else { 1 };
    // About 20 bytes per cell.
    let out = Vec::with_capacity(64 + tr.len() * cols * 20);
    let mut csv = TrajectoryCsv::new(out, joints_of(tr), rates, CSV_PIECE);
    let done = (0..tr.len()).try_for_each(|i| csv.row(tr, i));
    debug_assert!(done.is_ok());
    csv.finish().unwrap_or_default()
}

/// Size of the pieces [`write_trajectory_csv`] writes (bytes).
pub const CSV_PIECE: usize = 1 << 16;

/// The number of joints of a trajectory's rows.
fn joints_of(tr: &Trajectory) -> usize {
    tr.b_rad.first().map_or(0, Vec::len)
}

/// Writes [`trajectory_csv`]'s bytes to `w` in pieces of about 64 kB, so
/// that a long run's table is never held (nor its memory touched) whole.
///
/// # Errors
/// Any error of `w`.
pub fn write_trajectory_csv(
    w: &mut dyn std::io::Write,
    tr: &Trajectory,
    rates: bool,
) -> std::io::Result<()> {
    let mut csv = TrajectoryCsv::new(w, joints_of(tr), rates, CSV_PIECE);
    (0..tr.len()).try_for_each(|i| csv.row(tr, i))?;
    csv.finish().map(|_| ())
}

/// [`trajectory_csv`]'s table written row by row, as a run's samples come
/// (see [`crate::sim::RowSink`]): the header first, then each row's text
/// into a buffer that goes to the writer in pieces of about 64 kB.
pub struct TrajectoryCsv<W: std::io::Write> {
    w: W,
    buf: Vec<u8>,
    rates: bool,
    piece: usize,
}

impl<W: std::io::Write> TrajectoryCsv<W> {
    /// A table of rows with `joints` joints (and their rates when `rates`)
    /// for `w`, handed over whenever `piece` bytes are buffered
    /// ([`CSV_PIECE`] for a file).
    pub fn new(w: W, joints: usize, rates: bool, piece: usize) -> Self {
        let header = trajectory_header(joints, rates).join(",");
        let mut buf = Vec::with_capacity(piece.min(CSV_PIECE) + 64 * (header.len() + 8));
        buf.extend_from_slice(header.as_bytes());
        buf.push(b'\n');
        Self {
            w,
            buf,
            rates,
            piece,
        }
    }

    /// Appends row `i` of `tr`.
    ///
    /// # Errors
    /// Any error of the writer.
    pub fn row(&mut self, tr: &Trajectory, i: usize) -> std::io::Result<()> {
        let out = &mut self.buf;
        for (k, v) in row_cells(tr, i, self.rates).enumerate() {
            if k > 0 {
                out.push(b',');
            }
            decimal::push_f64(out, v);
        }
        out.push(b'\n');
        if out.len() >= self.piece {
            self.w.write_all(out)?;
            out.clear();
        }
        Ok(())
    }

    /// Writes what is buffered and returns the writer.
    ///
    /// # Errors
    /// Any error of the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.w.write_all(&self.buf)?;
        Ok(self.w)
    }
}

/// The cells of row `i` of [`trajectory_csv`]'s table: t, x, y, θ, the
/// joint angles, then their rates when `rates`.
fn row_cells(tr: &Trajectory, i: usize, rates: bool) -> impl Iterator<Item = f64> + '_ {
    let g = tr.g_world[i];
    let rate_cols: &[f64] = if rates { &tr.b_rate[i] } else { &[] };
    [tr.t_secs[i], g[0], g[1], g[2]]
        .into_iter()
        .chain(tr.b_rad[i].iter().copied())
        .chain(rate_cols.iter().copied())
}

/// [`check_finite_csv`] of [`trajectory_csv`]'s table, from the numbers
/// themselves: the same error for the same first non-finite cell.
///
/// # Errors
/// [`OutputError::NonFinite`] naming the first such cell's row and column.
pub fn check_finite_trajectory(
    path: &Path,
    tr: &Trajectory,
    rates: bool,
) -> Result<(), OutputError> {
    // A pass without early exits first (vectorised); the cell is looked
    // for only if there is one.
    let finite = |v: &[f64]| v.iter().fold(true, |ok, x| ok & x.is_finite());
    let all = finite(&tr.t_secs)
        & tr.g_world.iter().fold(true, |ok, g| ok & finite(g))
        & tr.b_rad.iter().fold(true, |ok, b| ok & finite(b))
        & (!rates || tr.b_rate.iter().fold(true, |ok, b| ok & finite(b)));
    if all {
        return Ok(());
    }
    (0..tr.len()).try_for_each(|i| check_finite_row(path, tr, i, rates))
}

/// [`check_finite_trajectory`] for row `i` alone.
///
/// # Errors
/// As [`check_finite_trajectory`].
pub fn check_finite_row(
    path: &Path,
    tr: &Trajectory,
    i: usize,
    rates: bool,
) -> Result<(), OutputError> {
    match row_cells(tr, i, rates)
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        None => Ok(()),
        Some((j, v)) => Err(OutputError::NonFinite {
            path: path.display().to_string(),
            row: i + 1,
            column: trajectory_header(joints_of(tr), rates).swap_remove(j),
            value: v.to_string(),
        }),
    }
}

/// The header npyz writes in front of a `.npy` array of `shape` elements
/// of `T` (NumPy format 1.0, little endian, C order): [`encode_npy`]'s bytes
/// up to its data, so that a field's values can follow as their own bytes
/// instead of element by element.
fn npy_header<T: npyz::AutoSerialize>(shape: &[u64]) -> Vec<u8> {
    use npyz::WriterBuilder;
    let mut out = Vec::with_capacity(128);
    let res = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut out)
        .write_header_only();
    // Writing to a Vec cannot fail.
    debug_assert!(res.is_ok(), ".npy header: {res:?}");
    out
}

/// The shape of a field's value array: (ny, nx) or (ny, nx, 2).
fn field_shape(f: &Field) -> Vec<u64> {
    let mut shape = vec![f.ny() as u64, f.nx() as u64];
    if f.channels() == 2 {
        shape.push(2);
    }
    shape
}

/// `.npy` file of a field as its header and its data, the values' own
/// bytes (borrowed on little-endian machines): float32 or float64 as computed, shape (ny, nx) or
/// (ny, nx, 2). Masked points are written as 0 (the mask is not NaN: write
/// `det` beside it to see where the system is singular).
#[must_use]
pub fn field_npy_parts(f: &Field) -> (Vec<u8>, Cow<'_, [u8]>) {
    let shape = field_shape(f);
    match &f.values {
        Values::F32(v) => (npy_header::<f32>(&shape), little_endian(v)),
        Values::F64(v) => (npy_header::<f64>(&shape), little_endian(v)),
    }
}

/// The little-endian bytes of `v`: its own memory where that is the
/// machine's order.
fn little_endian<T: bytemuck::Pod + LeBytes>(v: &[T]) -> Cow<'_, [u8]> {
    if cfg!(target_endian = "little") {
        Cow::Borrowed(bytemuck::cast_slice(v))
    } else {
        Cow::Owned(v.iter().flat_map(|x| x.le_bytes()).collect())
    }
}

/// Little-endian bytes of one float.
trait LeBytes {
    /// The value's bytes, least significant first.
    fn le_bytes(&self) -> Vec<u8>;
}

impl LeBytes for f32 {
    fn le_bytes(&self) -> Vec<u8> {
        self.to_le_bytes().to_vec()
    }
}

impl LeBytes for f64 {
    fn le_bytes(&self) -> Vec<u8> {
        self.to_le_bytes().to_vec()
    }
}

/// `.npy` file of a field's mask (`mask_npy`) as its header and the
/// mask's own bytes (a `bool` is one byte, 0 or 1).
#[must_use]
pub fn mask_npy_parts(f: &Field) -> (Vec<u8>, &[u8]) {
    let header = npy_header::<u8>(&[f.ny() as u64, f.nx() as u64]);
    (header, bytemuck::cast_slice::<bool, u8>(&f.valid))
}

/// Pretty-printed JSON of `value`, written atomically to `path`; a value
/// holding a non-finite number is refused ([`check_finite_json`]) and
/// nothing is written.
///
/// # Errors
/// [`OutputError::NonFiniteJson`], encoding or I/O failures.
#[cfg(test)]
pub(crate) fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    check_finite_json(path, value)?;
    let text = anyhow::Context::context(serde_json::to_string_pretty(value), "encoding JSON")?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header and the values' own bytes are the file npyz writes
    /// element by element, and the header is the one NumPy format 1.0
    /// spells for these dtypes.
    #[test]
    fn npy_parts_are_the_encoders() {
        for shape in [
            vec![0u64],
            vec![3],
            vec![2, 5],
            vec![7, 11, 2],
            vec![2048, 2048],
        ] {
            let n = shape.iter().product::<u64>() as usize;
            let f: Vec<f32> = (0..n).map(|k| k as f32 * 0.5).collect();
            let d: Vec<f64> = (0..n).map(|k| k as f64 * 0.25).collect();
            let u: Vec<u8> = (0..n).map(|k| (k % 2) as u8).collect();
            for (descr, mut ours, full, data) in [
                (
                    "<f4",
                    npy_header::<f32>(&shape),
                    encode_npy(&shape, &f).unwrap(),
                    bytemuck::cast_slice::<f32, u8>(&f),
                ),
                (
                    "<f8",
                    npy_header::<f64>(&shape),
                    encode_npy(&shape, &d).unwrap(),
                    bytemuck::cast_slice::<f64, u8>(&d),
                ),
                (
                    "|u1",
                    npy_header::<u8>(&shape),
                    encode_npy(&shape, &u).unwrap(),
                    &u[..],
                ),
            ] {
                assert_eq!(ours.len() % 64, 0, "{descr} {shape:?}");
                let dims: String = shape.iter().map(|s| format!("{s}, ")).collect();
                let dict =
                    format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({dims}), }}");
                assert_eq!(&ours[..8], b"\x93NUMPY\x01\x00", "{descr} {shape:?}");
                let len = u16::from_le_bytes([ours[8], ours[9]]) as usize;
                assert_eq!(len + 10, ours.len());
                let text = std::str::from_utf8(&ours[10..]).unwrap();
                assert_eq!(text.trim_end_matches([' ', '\n']), dict);
                assert!(text.ends_with('\n'));
                ours.extend_from_slice(data);
                assert!(ours == full, "{descr} {shape:?}");
            }
        }
    }

    #[test]
    fn non_finite_cells_are_refused() {
        let p = Path::new("t.csv");
        assert!(check_finite_csv(p, b"t,x\n0,1\n1,2.5e-3\n").is_ok());
        assert!(check_finite_csv(p, b"name,x\ninfo,1\nnano,2\n").is_ok());
        for bad in ["NaN", "inf", "-inf"] {
            let text = format!("t,x\n0,1\n1,{bad}\n");
            let err = check_finite_csv(p, text.as_bytes()).unwrap_err();
            assert!(err.to_string().contains("row 2, column `x`"), "{err}");
        }
        // Rows ended by a lone carriage return are rows too.
        let err = check_finite_csv(p, b"t,x\r0,1\r1,NaN\r").unwrap_err();
        assert!(err.to_string().contains("row 2, column `x`"), "{err}");
        assert!(check_finite_csv(p, b"nan,inf\n0,1\n").is_ok());
    }

    #[test]
    fn trajectory_csv_is_the_table_of_its_cells() {
        use crate::sim::{Ending, Trajectory};
        let tr = Trajectory {
            t_secs: vec![0.0, 0.01, 40.0],
            g_world: vec![
                [0.0, -0.0, 1e-7],
                [13.611075366623641, -2.5e-12, 3.0],
                [1e16, 0.1, -7.25],
            ],
            b_rad: vec![
                vec![0.3, -0.4],
                vec![0.30000000000000004, 2.0],
                vec![-1.0, 5e-324],
            ],
            b_rate: vec![vec![0.0, 1.5], vec![-0.15, 1e-300], vec![7.0, -0.0]],
            ending: Ending::Completed,
            constraint_residual: 0.0,
            stats: crate::sim::integrator::Stats::default(),
        };
        for rates in [false, true] {
            let mut t = Table::new(&trajectory_header(2, rates));
            for i in 0..tr.len() {
                let g = tr.g_world[i];
                let mut row = vec![tr.t_secs[i], g[0], g[1], g[2]];
                row.extend(&tr.b_rad[i]);
                if rates {
                    row.extend(&tr.b_rate[i]);
                }
                t.row(row);
            }
            let text = t.into_string();
            assert_eq!(String::from_utf8(trajectory_csv(&tr, rates)).unwrap(), text);
            let mut streamed = Vec::new();
            write_trajectory_csv(&mut streamed, &tr, rates).unwrap();
            assert_eq!(String::from_utf8(streamed).unwrap(), text);
        }
    }

    /// The streamed table's pieces join to the whole one, and the check on
    /// the numbers gives the text check's error.
    #[test]
    fn trajectory_pieces_and_finite_check() {
        use crate::sim::{Ending, Trajectory};
        let n = 5000;
        let mut tr = Trajectory {
            t_secs: (0..n).map(|i| i as f64 * 0.01).collect(),
            g_world: (0..n)
                .map(|i| [(i as f64).sin(), 1.0 / (1.0 + i as f64), 0.1])
                .collect(),
            b_rad: (0..n).map(|i| vec![(i as f64 * 0.3).cos(), -0.4]).collect(),
            b_rate: (0..n).map(|i| vec![1e-7 * i as f64, 2.5]).collect(),
            ending: Ending::Completed,
            constraint_residual: 0.0,
            stats: crate::sim::integrator::Stats::default(),
        };
        let mut streamed = Vec::new();
        write_trajectory_csv(&mut streamed, &tr, true).unwrap();
        assert!(streamed.len() > 3 * CSV_PIECE);
        assert_eq!(streamed, trajectory_csv(&tr, true));
        let p = Path::new("t.csv");
        assert!(check_finite_trajectory(p, &tr, true).is_ok());
        for (row, col, v) in [
            (17, 5, f64::NAN),
            (4000, 2, f64::INFINITY),
            (3, 7, f64::NEG_INFINITY),
        ] {
            let mut bad = tr.clone();
            match col {
                0..=3 if col == 0 => bad.t_secs[row] = v,
                1..=3 => bad.g_world[row][col - 1] = v,
                4 | 5 => bad.b_rad[row][col - 4] = v,
                _ => bad.b_rate[row][col - 6] = v,
            }
            let want = check_finite_csv(p, &trajectory_csv(&bad, true)).unwrap_err();
            let got = check_finite_trajectory(p, &bad, true).unwrap_err();
            assert_eq!(got.to_string(), want.to_string());
        }
        tr.b_rate[0][0] = f64::NAN;
        assert!(check_finite_trajectory(p, &tr, false).is_ok());
    }

    #[test]
    fn non_finite_json_is_refused() {
        use serde_json::json;
        let p = Path::new("s.json");
        let ok = json!({"a": 1.5, "loops": [{"bvi": null, "warning": null,
            "stokes": {"dA_x": null}, "area": 0.2}]});
        assert!(check_finite_json(p, &ok).is_ok());
        let bad = json!({"orbits": [{"residual": f64::NAN}]});
        let err = check_finite_json(p, &bad).unwrap_err().to_string();
        assert!(err.contains("`orbits[0].residual`"), "{err}");
        let bad = json!({"x": [1.0, f64::INFINITY]});
        assert!(check_finite_json(p, &bad).is_err());
        let dir = std::env::temp_dir().join(format!("snakephase-nanjson-{}", std::process::id()));
        let path = dir.join("sub/s.json");
        assert!(write_json(&path, &json!({"t": f64::NAN})).is_err());
        assert!(!path.exists() && !dir.exists());
    }

    #[test]
    fn a_non_finite_table_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("snakephase-nonfinite-{}", std::process::id()));
        let path = dir.join("o.csv");
        let mut t = Table::new(&["t", "x"]);
        t.row([0.0, f64::NAN]);
        assert!(write_atomic(&path, &t.into_bytes()).is_err());
        assert!(!path.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
