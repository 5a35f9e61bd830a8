//! The image data of a PNG (its IDAT zlib stream) deflated in row bands in
//! parallel. The png crate deflates in one thread through a streaming
//! writer; a figure's 2 MB of pixels take it ~9 ms. Here each band is
//! deflated on its own (miniz_oxide, the same level-3 compressor), every band
//! but the last ending in a sync flush — an empty stored block, so the bands'
//! raw deflate streams concatenate into one valid stream, as pigz does — and
//! the zlib Adler-32 is combined from the bands' own. A band's matches cannot
//! reach into the band before it, which costs a few hundred bytes per seam.

use miniz_oxide::deflate::core::{
    compress_to_output, create_comp_flags_from_zip_params, CompressorOxide, TDEFLFlush, TDEFLStatus,
};
use rayon::prelude::*;

/// Most bands an image is split into; fixed (not the thread count) so the
/// bytes written do not depend on the machine.
const MAX_BANDS: usize = 4;

/// Fewest rows in a band.
const MIN_BAND_ROWS: usize = 64;

/// The zlib level of the bands (miniz_oxide's greedy parsing, 4 probes).
const LEVEL: i32 = 3;

/// The zlib stream (RFC 1950) of `pixels`' scanlines of `row_bytes` each,
/// every row behind PNG filter byte 0 (none): the content of a PNG's IDAT
/// chunks. `None` if the compressor fails.
pub(super) fn unfiltered_zlib(pixels: &[u8], row_bytes: usize) -> Option<Vec<u8>> {
    let row_bytes = row_bytes.max(1);
    let rows = pixels.len() / row_bytes;
    let bands = (rows / MIN_BAND_ROWS).clamp(1, MAX_BANDS);
    let per_band = rows.div_ceil(bands).max(1);
    let parts: Vec<&[u8]> = pixels.chunks(per_band * row_bytes).collect();
    let last = parts.len().saturating_sub(1);
    let deflated: Vec<Option<(Vec<u8>, u32, usize)>> = parts
        .par_iter()
        .enumerate()
        .map(|(k, band)| deflate_band(band, row_bytes, k == last))
        .collect();
    // CMF 0x78: deflate, 32 KiB window; FLG 0x5E: "fast" level, check bits.
    let mut out = vec![0x78, 0x5E];
    let mut adler = 1u32;
    for part in deflated {
        let (bytes, a, len) = part?;
        out.extend_from_slice(&bytes);
        adler = adler32_combine(adler, a, len);
    }
    if parts.is_empty() {
        // No rows: an empty final block.
        out.extend_from_slice(&[0x03, 0x00]);
    }
    out.extend_from_slice(&adler.to_be_bytes());
    Some(out)
}

/// One band's raw deflate stream (final only if `last`), the Adler-32 of
/// its filtered bytes and their count.
fn deflate_band(band: &[u8], row_bytes: usize, last: bool) -> Option<(Vec<u8>, u32, usize)> {
    let mut raw = Vec::with_capacity(band.len() + band.len() / row_bytes + 1);
    for row in band.chunks(row_bytes) {
        raw.push(0);
        raw.extend_from_slice(row);
    }
    let mut d = CompressorOxide::new(create_comp_flags_from_zip_params(LEVEL, 0, 0));
    let flush = if last {
        TDEFLFlush::Finish
    } else {
        TDEFLFlush::Sync
    };
    let mut out = Vec::with_capacity(raw.len() / 4);
    let (status, _) = compress_to_output(&mut d, &raw, flush, |b| {
        out.extend_from_slice(b);
        true
    });
    let done = match flush {
        TDEFLFlush::Finish => status == TDEFLStatus::Done,
        _ => status == TDEFLStatus::Okay,
    };
    done.then(|| (out, adler2::adler32_slice(&raw), raw.len()))
}

/// The Adler-32 of two byte strings joined, from the first's checksum `a`,
/// the second's `b` and the second's length (zlib's `adler32_combine`).
fn adler32_combine(a: u32, b: u32, len_b: usize) -> u32 {
    const BASE: u64 = 65_521;
    let rem = len_b as u64 % BASE;
    let a_lo = u64::from(a & 0xffff);
    let mut lo = a_lo + u64::from(b & 0xffff) + BASE - 1;
    let mut hi = (rem * a_lo) % BASE + u64::from(a >> 16) + u64::from(b >> 16) + BASE - rem;
    lo %= BASE;
    hi %= BASE;
    (lo | (hi << 16)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_checksum_is_the_checksum_of_the_whole() {
        let data: Vec<u8> = (0..200_000u32).map(|i| (i * 7 + i / 13) as u8).collect();
        for cut in [0, 1, 65_520, 65_521, 100_000, 200_000] {
            let (x, y) = data.split_at(cut);
            let joined =
                adler32_combine(adler2::adler32_slice(x), adler2::adler32_slice(y), y.len());
            assert_eq!(joined, adler2::adler32_slice(&data), "cut at {cut}");
        }
    }

    #[test]
    fn banded_stream_inflates_to_the_filtered_rows() {
        // Smooth rows with repeats (as figures are) and noise.
        for (w, h) in [(300usize, 1usize), (97, 64), (640, 300), (5, 1000)] {
            let row = w * 4;
            let pixels: Vec<u8> = (0..row * h)
                .map(|i| ((i / 40) as u8).wrapping_mul(3) ^ (((i * 2_654_435_761) >> 29) as u8 & 1))
                .collect();
            let z = unfiltered_zlib(&pixels, row).expect("deflates");
            let back = miniz_oxide::inflate::decompress_to_vec_zlib(&z).expect("valid zlib");
            let want: Vec<u8> = pixels
                .chunks(row)
                .flat_map(|r| std::iter::once(0).chain(r.iter().copied()))
                .collect();
            assert_eq!(back, want, "{w}×{h}");
        }
    }
}
