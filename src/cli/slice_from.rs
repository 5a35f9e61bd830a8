//! `field --slice-from FILE`: the passive joints' values for a height map
//! taken from where the robot actually moves — a run's trajectory CSV (each
//! joint off the axes at its mean over the run's last period) or an orbit
//! JSON of `orbit kinematic|dynamic` (each passive joint's mean over the
//! first stable orbit's period).

use std::io::Read as _;
use std::path::Path;

use anyhow::Result;
use snakephase::model::{Commanded, Snake};

use super::usage;

/// Largest file read (a trajectory CSV of a few million samples).
const MAX_BYTES: u64 = 2 << 30;

/// The joints off the commanded axes with the value each is held at
/// (0-based joint, rad), read from `path`: `.json` an orbit file, any other
/// a trajectory CSV whose last `period_secs` are averaged.
///
/// # Errors
/// A usage error for an unreadable file, one without the joints' columns
/// or values, or a robot of another size.
pub(crate) fn slices_from(
    path: &Path,
    snake: &Snake,
    cmd: Commanded,
    period_secs: f64,
) -> Result<Vec<(usize, f64)>> {
    let name = path.display().to_string();
    let mut input =
        snakephase::export::open_input(path, "--slice-from", MAX_BYTES).map_err(usage)?;
    let off_axes: Vec<usize> = (0..snake.joints())
        .filter(|&j| j != cmd.first.index() && j != cmd.second.index())
        .collect();
    let is_json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if is_json {
        let mut text = String::new();
        input
            .read_to_string(&mut text)
            .map_err(|e| usage(snakephase::export::input_error(&input, e)))?;
        return from_orbit(&text, &name, snake, &off_axes);
    }
    let mut rd = csv::Reader::from_reader(input);
    let headers = rd
        .headers()
        .map_err(|e| usage(format!("--slice-from {name}: {e}")))?
        .clone();
    let col = |want: &str| headers.iter().position(|h| h.trim() == want);
    let t_col = col("t").ok_or_else(|| usage(format!("--slice-from {name}: no column t")))?;
    let cols: Vec<usize> = off_axes
        .iter()
        .map(|j| {
            col(&format!("a{}", j + 1)).ok_or_else(|| {
                usage(format!(
                    "--slice-from {name}: no column a{} (a {}-link robot's run has a1..a{})",
                    j + 1,
                    snake.links(),
                    snake.joints()
                ))
            })
        })
        .collect::<Result<_>>()?;
    if col(&format!("a{}", snake.joints() + 1)).is_some() {
        return Err(usage(format!(
            "--slice-from {name}: the run is of a robot with more than {} links",
            snake.links()
        )));
    }
    let mut rows: Vec<(f64, Vec<f64>)> = Vec::new();
    for (k, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| usage(format!("--slice-from {name}: {e}")))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| usage(format!("--slice-from {name}: row {} is not numeric", k + 2)))
        };
        let vals = cols.iter().map(|&c| num(c)).collect::<Result<Vec<f64>>>()?;
        rows.push((num(t_col)?, vals));
    }
    let Some(t_last) = rows.last().map(|r| r.0) else {
        return Err(usage(format!("--slice-from {name}: no samples")));
    };
    let last: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| r.0 >= t_last - period_secs - 1e-9)
        .map(|r| &r.1)
        .collect();
    let n = last.len() as f64;
    Ok(off_axes
        .iter()
        .enumerate()
        .map(|(k, &j)| (j, last.iter().map(|v| v[k]).sum::<f64>() / n))
        .collect())
}

/// The off-axis joints' means over the first stable orbit of an orbit JSON
/// (`passive_mean_rad` of a kinematic orbit, the first harmonic's offset of
/// a dynamic one); a joint the orbit commands is refused.
fn from_orbit(
    text: &str,
    name: &str,
    snake: &Snake,
    off_axes: &[usize],
) -> Result<Vec<(usize, f64)>> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| usage(format!("--slice-from {name}: not an orbit JSON: {e}")))?;
    let orbits = v["orbits"]
        .as_array()
        .ok_or_else(|| usage(format!("--slice-from {name}: no key orbits")))?;
    let orbit = orbits
        .iter()
        .find(|o| o["stable"].as_bool() == Some(true))
        .ok_or_else(|| usage(format!("--slice-from {name}: no stable orbit in the file")))?;
    // (joint name, mean) pairs of either model's orbit.
    let means: Vec<(String, f64)> = if let Some(js) = orbit["joints"]
        .as_array()
        .filter(|j| j.first().is_some_and(|x| x.is_object()))
    {
        js.iter()
            .filter_map(|j| Some((j["joint"].as_str()?.to_string(), j["offset_rad"].as_f64()?)))
            .collect()
    } else {
        let names = orbit["joints"].as_array().cloned().unwrap_or_default();
        let vals = orbit["passive_mean_rad"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        names
            .iter()
            .zip(&vals)
            .filter_map(|(n, x)| Some((n.as_str()?.to_string(), x.as_f64()?)))
            .collect()
    };
    off_axes
        .iter()
        .map(|&j| {
            let want = format!("a{}", j + 1);
            means
                .iter()
                .find(|(n, _)| *n == want)
                .map(|&(_, m)| (j, m))
                .ok_or_else(|| {
                    usage(format!(
                        "--slice-from {name}: the orbit has no passive {want} (this grid's {}-link robot holds it off the axes)",
                        snake.links()
                    ))
                })
        })
        .collect()
}
