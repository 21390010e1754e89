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

/// Seconds `standardise` takes on `take`, the best of three runs (the mapper's
/// cost, with the least of this machine's noise).
fn best_of_three(take: &Take) -> (f64, bool) {
    let mut best = f64::INFINITY;
    let mut ok = false;
    for _ in 0..3 {
        let t0 = std::time::Instant::now();
        ok = standardise(take, &StandardiseParams::default(), None).is_ok();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (best, ok)
}

/// A flat skeleton of N siblings cost the mapper O(N^3) (800 siblings, a 90 KB
/// file: 175 s). Checked as a ratio of two sizes in the same run, not against a
/// clock: 4 x the joints may cost at most 24 x the time (measured about 7 x; the
/// cubic mapper took 64 x).
#[test]
fn flat_skeletons_of_sibling_joints_cost_near_linear_time_in_joints() {
    let mut times = Vec::new();
    for n in [100, 400, 800, 3200] {
        let (s, ok) = best_of_three(&flat_siblings(n));
        eprintln!(
            "{n} siblings: {s:.4} s ({})",
            if ok { "mapped" } else { "refused" }
        );
        times.push((n, s));
    }
    let at = |n: usize| times.iter().find(|t| t.0 == n).map_or(0.0, |t| t.1);
    let ratio = at(3200) / at(800).max(1e-4);
    assert!(ratio < 24.0, "3200 siblings cost {ratio:.1} x 800 siblings");
}

/// One chain of N joints under a root (4,000: the deepest skeleton the readers
/// allow) is refused, at a cost near linear in N (the reach looks a bounded
/// number of levels down): 8 x the joints may cost at most 32 x the time
/// (measured about 6 x; a quadratic reach would take 64 x).
#[test]
fn chains_of_joints_are_refused_in_near_linear_time() {
    let chain = |n: usize| {
        let mut s = String::from(
            "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n",
        );
        for k in 0..n {
            s.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 1 0\n"));
        }
        s.push_str("End Site\n{\nOFFSET 0 1 0\n}\n");
        for _ in 0..=n {
            s.push_str("}\n");
        }
        s.push_str("MOTION\nFrames: 60\nFrame Time: 0.01\n");
        for f in 0..60 {
            s.push_str(&format!("{} 0 0\n", f as f64 * 0.5));
        }
        parse_bvh(s.as_bytes(), "chain.bvh", &ReadOptions::default()).unwrap()
    };
    let (small, ok_small) = best_of_three(&chain(500));
    let (large, ok_large) = best_of_three(&chain(4000));
    eprintln!("chain of 500: {small:.4} s, of 4,000: {large:.4} s");
    assert!(!ok_small && !ok_large, "a chain is no human skeleton");
    let ratio = large / small.max(1e-4);
    assert!(ratio < 32.0, "4,000 joints cost {ratio:.1} x 500");
}
