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

/// A BVH of a root with `n` sibling joints spread over a sphere (each a
/// plausible limb: same length, many pairs mirrored and rising), 60 frames.
fn flat_siblings(n: usize) -> Take {
    let mut s = String::from(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n",
    );
    for k in 0..n {
        // A spiral over the unit sphere.
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
        let a = k as f64 * 2.399_963;
        let r = (1.0 - z * z).sqrt();
        let (x, y) = (r * a.cos(), r * a.sin());
        s.push_str(&format!(
            "JOINT j{k}\n{{\nOFFSET {:.4} {:.4} {:.4}\nCHANNELS 0\n}}\n",
            40.0 * x,
            40.0 * y,
            40.0 * z
        ));
    }
    s.push_str("}\nMOTION\nFrames: 60\nFrame Time: 0.01\n");
    for f in 0..60 {
        s.push_str(&format!("{} 0 0\n", f as f64 * 0.5));
    }
    parse_bvh(s.as_bytes(), "flat.bvh", &ReadOptions::default()).unwrap()
}

#[test]
fn flat_skeleton_of_800_sibling_joints_is_mapped_or_refused_in_under_a_second() {
    let mut times = Vec::new();
    for n in [100, 200, 400, 800, 3200] {
        let take = flat_siblings(n);
        let t0 = std::time::Instant::now();
        let r = standardise(&take, &StandardiseParams::default(), None);
        let s = t0.elapsed().as_secs_f64();
        eprintln!(
            "{n} siblings: {s:.3} s ({})",
            if r.is_ok() { "mapped" } else { "refused" }
        );
        times.push((n, s));
    }
    let at = |n: usize| times.iter().find(|t| t.0 == n).map_or(0.0, |t| t.1);
    assert!(at(800) < 1.0, "800 siblings: {:.3} s", at(800));
    assert!(at(3200) < 4.0, "3200 siblings: {:.3} s", at(3200));
}

/// One chain of 4,000 joints (the deepest skeleton the readers allow) under a
/// root: refused quickly, though the mapper's reach is O(n x depth).
#[test]
fn chain_of_4000_joints_is_refused_in_under_a_second() {
    let mut s = String::from(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n",
    );
    for k in 0..4000 {
        s.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 1 0\n"));
    }
    s.push_str("End Site\n{\nOFFSET 0 1 0\n}\n");
    for _ in 0..4001 {
        s.push_str("}\n");
    }
    s.push_str("MOTION\nFrames: 60\nFrame Time: 0.01\n");
    for f in 0..60 {
        s.push_str(&format!("{} 0 0\n", f as f64 * 0.5));
    }
    let take = parse_bvh(s.as_bytes(), "chain.bvh", &ReadOptions::default()).unwrap();
    let t0 = std::time::Instant::now();
    let r = standardise(&take, &StandardiseParams::default(), None);
    let secs = t0.elapsed().as_secs_f64();
    eprintln!("chain of 4,000: {secs:.3} s");
    assert!(r.is_err());
    assert!(secs < 1.0, "{secs:.3} s");
}
