//! The structural mapper, unit and up-axis detection on generated skeletons in
//! the conventions of many exporters (`synth::families`), written as BVH and read
//! back: every human family imports with the right up axis, unit and a 0.7-1.1 m
//! leg; non-human skeletons are refused, naming the chain not found.

use buyofu::formats::bvh_write::write_bvh;
use buyofu::formats::{ReadOptions, parse_bvh};
use buyofu::skeleton::Take;
use buyofu::skeleton::standard_body::Point;
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use buyofu::synth::families::{families, family_take, non_human_takes};

fn round_trip(t: &Take) -> Take {
    let mut buf = Vec::new();
    write_bvh(t, &mut buf).unwrap();
    parse_bvh(&buf, "family.bvh", &ReadOptions::default()).unwrap()
}

fn rest(st: &StandardisedTake, p: Point) -> glam::DVec3 {
    let v = st.rest[p.index()];
    glam::DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

#[test]
fn every_family_imports_with_right_up_axis_units_and_leg() {
    let mut ok = 0;
    let all = families();
    let mut failures = Vec::new();
    for f in &all {
        let take = round_trip(&family_take(f, 40, 0.3));
        let st = match standardise(&take, &StandardiseParams::default(), None) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{}: {e}", f.name));
                continue;
            }
        };
        let mut why = Vec::new();
        if st.up_axis != f.up.name() {
            why.push(format!("up {} != {}", st.up_axis, f.up.name()));
        }
        if st.units != f.unit {
            why.push(format!("units {} != {}", st.units, f.unit));
        }
        if !(0.7..1.1).contains(&st.own_leg_m) {
            why.push(format!("leg {:.3} m", st.own_leg_m));
        }
        // Left is +x, up is +y, in the standardised rest pose.
        if rest(&st, Point::LWrist).x <= 0.0 || rest(&st, Point::RWrist).x >= 0.0 {
            why.push("wrists on the wrong sides".into());
        }
        if rest(&st, Point::LKnee).x <= 0.0 || rest(&st, Point::RAnkle).x >= 0.0 {
            why.push("legs on the wrong sides".into());
        }
        if rest(&st, Point::HeadTop).y <= rest(&st, Point::NeckBase).y
            || rest(&st, Point::LKnee).y >= 0.0
        {
            why.push("not upright".into());
        }
        if rest(&st, Point::LToe).z <= rest(&st, Point::LAnkle).z {
            why.push("toe not forward".into());
        }
        eprintln!(
            "{:20} map {:10} up {} units {:8} leg {:.3} m {}",
            f.name,
            st.body_map,
            st.up_axis,
            st.units,
            st.own_leg_m,
            why.join("; ")
        );
        if why.is_empty() {
            ok += 1;
        } else {
            failures.push(format!("{}: {}", f.name, why.join("; ")));
        }
    }
    eprintln!("{ok} of {} families import right", all.len());
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn non_human_skeletons_are_refused_naming_the_chain() {
    for (name, take) in non_human_takes(10) {
        let take = round_trip(&take);
        let e = standardise(&take, &StandardiseParams::default(), None)
            .err()
            .unwrap_or_else(|| panic!("{name} was accepted as a human"));
        let msg = e.to_string();
        eprintln!("{name}: {msg}");
        assert!(msg.contains("no human body found"), "{name}: {msg}");
        assert!(msg.contains("body-map"), "{name}: {msg}");
    }
}
