//! `simulate dynamic --from-orbit FILE`: the start of a run on a periodic
//! orbit that `orbit dynamic --json` found — the passive joints' angles and
//! rates of the first stable orbit's `state` at t = 0, named by its
//! `state_names` (`a2`, …, then `da2`, …).

use std::path::Path;

use anyhow::Result;
use serde_json::Value;
use snakephase::gait::JointInput;
use snakephase::model::Snake;

use super::usage;

/// Largest orbit file read.
const MAX_BYTES: u64 = 16 << 20;

/// The passive joints' angles (rad) and rates (rad/s), in the order of
/// `passive` (0-based joints), of the first stable orbit in `path`, checked
/// against this run: a dynamic orbit, of these passive joints, and of this
/// gait (`gait_text` as typed, or for an orbit of the sinusoid A1 + B1 cos ωt
/// an `input` equal to it).
///
/// # Errors
/// A usage error for an unreadable file, one that is no dynamic orbit JSON,
/// has no stable orbit, names other joints, or is of another gait.
pub(crate) fn orbit_state(
    path: &Path,
    snake: &Snake,
    passive: &[usize],
    gait_text: &str,
    input: &dyn JointInput,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let name = path.display().to_string();
    let bad = |what: String| usage(format!("--from-orbit {name}: {what}"));
    let bytes = snakephase::export::read_input(path, "--from-orbit", MAX_BYTES).map_err(usage)?;
    let v: Value =
        serde_json::from_slice(&bytes).map_err(|e| bad(format!("not an orbit JSON: {e}")))?;
    if v["model"].as_str() != Some("dynamic") {
        return Err(bad(
            "not an `orbit dynamic` file (a kinematic orbit has no joint rates)".into(),
        ));
    }
    check_gait(&v["input"], gait_text, input).map_err(bad)?;
    let orbit = v["orbits"]
        .as_array()
        .ok_or_else(|| bad("no key orbits".into()))?
        .iter()
        .find(|o| o["stable"].as_bool() == Some(true))
        .ok_or_else(|| bad("no stable orbit in the file".into()))?;
    let names: Vec<&str> = orbit["state_names"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let state: Vec<f64> = orbit["state"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    if names.is_empty() || names.len() != state.len() {
        return Err(bad("the orbit has no state with state_names".into()));
    }
    let value = |want: &str| names.iter().position(|n| *n == want).map(|k| state[k]);
    let mut angles = Vec::with_capacity(passive.len());
    let mut rates = Vec::with_capacity(passive.len());
    for &j in passive {
        let a = format!("a{}", j + 1);
        match (value(&a), value(&format!("d{a}"))) {
            (Some(x), Some(r)) if x.is_finite() && r.is_finite() => {
                angles.push(x);
                rates.push(r);
            }
            _ => {
                return Err(bad(format!(
                    "the orbit's state ({}) has no {a} and d{a}: it is of another robot than this {}-link one",
                    names.join(", "),
                    snake.links()
                )))
            }
        }
    }
    if names.len() != 2 * passive.len() {
        return Err(bad(format!(
            "the orbit's state ({}) is of another robot than this {}-link one",
            names.join(", "),
            snake.links()
        )));
    }
    Ok((angles, rates))
}

/// Checks that the orbit's `input` is this run's gait: the same angle at
/// 16 times over its period (a gait typed differently but equal passes).
fn check_gait(input: &Value, gait_text: &str, gait: &dyn JointInput) -> Result<(), String> {
    let (theirs, described): (Box<dyn Fn(f64) -> f64>, String) =
        if let Some(g) = input["gait"].as_str() {
            let spec = snakephase::gait::parse_gait(g)
                .map_err(|e| format!("its gait '{g}' does not parse: {e}"))?;
            (
                Box::new(move |t| spec.input.at(t).angle_rad),
                format!("'{g}'"),
            )
        } else if let (Some(a1), Some(b1), Some(w)) = (
            input["A1"].as_f64(),
            input["B1"].as_f64(),
            input["omega"].as_f64(),
        ) {
            (
                Box::new(move |t| a1 + b1 * (w * t).cos()),
                format!("a = {a1} + {b1}*cos({w}*t)"),
            )
        } else {
            return Err("the file does not say which gait its orbit is of".into());
        };
    let period = input["period"]
        .as_f64()
        .or_else(|| input["omega"].as_f64().map(|w| std::f64::consts::TAU / w))
        .filter(|p| p.is_finite() && *p > 0.0)
        .unwrap_or(std::f64::consts::TAU);
    let same = (0..16).all(|k| {
        let t = period * f64::from(k) / 16.0;
        let (a, b) = (gait.at(t).angle_rad, theirs(t));
        (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
    });
    if same {
        Ok(())
    } else {
        Err(format!(
            "the orbit is of the gait {described}, not this run's '{gait_text}'"
        ))
    }
}
