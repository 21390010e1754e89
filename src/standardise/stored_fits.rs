//! The sensor-to-joint offsets a sensor take was imported with, as stored text.
//!
//! A session calibration (`calibration`) fits the offsets once over every take
//! of the session; the take alone would give other offsets, and for a joint the
//! take does not move, wrong ones. The store keeps each sensor take's fits so
//! that `buyofu joints` prints the centres the import used, not a fresh per-take
//! estimate. The text is JSON: `{"version":1,"joints":{"r_knee":{"c":[x,y,z],
//! "l":[x,y,z],"residual_mm":F,"observability":F,"second_observability":F,
//! "hinge":B,"determined":B},..}}`, offsets in metres in the two sensors'
//! frames (`c`: the segment nearer the waist, `l`: the other).

use super::joint_centres::{JointFit, N_JOINTS, SensorJoint};
use glam::DVec3;
use serde_json::{Value, json};

/// Format version of the stored text.
const VERSION: u64 = 1;

fn vec3(v: DVec3) -> Value {
    json!([v.x, v.y, v.z])
}

/// The fits as stored text.
pub fn fits_to_json(fits: &[JointFit; N_JOINTS]) -> String {
    let joints: serde_json::Map<String, Value> = fits
        .iter()
        .map(|f| {
            (
                f.joint.name().to_string(),
                json!({
                    "c": vec3(f.c),
                    "l": vec3(f.l),
                    "residual_mm": f.residual_mm,
                    "observability": f.observability,
                    "second_observability": f.second_observability,
                    "hinge": f.hinge,
                    "determined": f.determined,
                }),
            )
        })
        .collect();
    json!({"version": VERSION, "joints": joints}).to_string()
}

fn read_vec3(v: &Value, what: &str) -> Result<DVec3, String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("{what}: expected [x, y, z]"))?;
    let c: Vec<f64> = a
        .iter()
        .map(|x| x.as_f64().filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("{what}: expected three finite numbers"))?;
    Ok(DVec3::new(c[0], c[1], c[2]))
}

/// Reads stored text back; the error says what was expected.
pub fn fits_from_json(text: &str) -> Result<[JointFit; N_JOINTS], String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    match v["version"].as_u64() {
        Some(VERSION) => {}
        other => return Err(format!("version {other:?}, expected {VERSION}")),
    }
    let joints = v["joints"]
        .as_object()
        .ok_or("`joints`: expected an object")?;
    let mut out = Vec::with_capacity(N_JOINTS);
    for j in SensorJoint::ALL {
        let f = joints
            .get(j.name())
            .ok_or_else(|| format!("`joints`: no `{}`", j.name()))?;
        let num = |k: &str| {
            f[k].as_f64()
                .ok_or_else(|| format!("`{}.{k}`: expected a number", j.name()))
        };
        let flag = |k: &str| {
            f[k].as_bool()
                .ok_or_else(|| format!("`{}.{k}`: expected true or false", j.name()))
        };
        out.push(JointFit {
            joint: j,
            c: read_vec3(&f["c"], &format!("`{}.c`", j.name()))?,
            l: read_vec3(&f["l"], &format!("`{}.l`", j.name()))?,
            residual_mm: num("residual_mm")?,
            observability: num("observability")?,
            second_observability: num("second_observability")?,
            hinge: flag("hinge")?,
            determined: flag("determined")?,
        });
    }
    out.try_into()
        .map_err(|_| "expected one fit per joint".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fits() -> [JointFit; N_JOINTS] {
        std::array::from_fn(|i| JointFit {
            joint: SensorJoint::ALL[i],
            c: DVec3::new(0.01 * i as f64, -0.02, 1.0 / 3.0),
            l: DVec3::new(-0.1, 0.07 * i as f64, 1e-9),
            residual_mm: 0.5 + i as f64,
            observability: 0.1,
            second_observability: 0.2,
            hinge: i % 2 == 0,
            determined: i % 3 != 0,
        })
    }

    /// serde_json's default number parser may miss the nearest double by an
    /// ulp or so; offsets are metres, so 1e-12 is far below anything measured.
    #[test]
    fn fits_round_trip() {
        let f = fits();
        let back = fits_from_json(&fits_to_json(&f)).expect("read back");
        for (a, b) in f.iter().zip(&back) {
            assert_eq!(
                (a.joint, a.hinge, a.determined),
                (b.joint, b.hinge, b.determined)
            );
            assert!((a.c - b.c).abs().max_element() < 1e-12, "{a:?} {b:?}");
            assert!((a.l - b.l).abs().max_element() < 1e-12, "{a:?} {b:?}");
            for (x, y) in [
                (a.residual_mm, b.residual_mm),
                (a.observability, b.observability),
                (a.second_observability, b.second_observability),
            ] {
                assert!((x - y).abs() < 1e-12, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn damaged_text_is_refused_with_what_was_expected() {
        let good = fits_to_json(&fits());
        for (bad, says) in [
            ("{", "not JSON"),
            (r#"{"version":2,"joints":{}}"#, "version"),
            (r#"{"version":1,"joints":{}}"#, "no `neck`"),
            (
                &good.replace("\"hinge\":true", "\"hinge\":1"),
                "expected true or false",
            ),
        ] {
            let e = fits_from_json(bad).expect_err(bad);
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
