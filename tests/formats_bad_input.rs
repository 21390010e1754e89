//! Malformed input: every error names the file, the line and what was expected.
//! Also: the readers never panic on random or mutated input (proptest).

use std::path::PathBuf;

use buyofu::formats::{
    AsfSkeleton, FormatError, Limits, ReadOptions, parse_amc, parse_asf, parse_bvh, read_amc,
    read_asf, read_bvh,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/formats")
        .join(name)
}

fn strict() -> ReadOptions {
    ReadOptions::default()
}

fn lenient() -> ReadOptions {
    ReadOptions {
        lenient: true,
        ..ReadOptions::default()
    }
}

/// Asserts the message names `file`, `line N` and contains every needle.
#[track_caller]
fn check(err: FormatError, file: &str, line: usize, needles: &[&str]) {
    let msg = err.to_string();
    assert!(msg.contains(file), "message lacks file {file}: {msg}");
    assert!(
        msg.contains(&format!("line {line},")),
        "message lacks line {line}: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "message lacks {n:?}: {msg}");
    }
    assert!(err.file().contains(file));
    assert_eq!(err.pos().map(|p| p.line), Some(line));
}

#[track_caller]
fn bvh_err(name: &str, opts: &ReadOptions) -> FormatError {
    match read_bvh(&fixture(name), opts) {
        Ok(_) => panic!("{name} parsed but should not"),
        Err(e) => e,
    }
}

fn tiny_asf() -> AsfSkeleton {
    read_asf(&fixture("tiny.asf"), &strict()).unwrap()
}

#[track_caller]
fn asf_err(name: &str) -> FormatError {
    match read_asf(&fixture(name), &strict()) {
        Ok(_) => panic!("{name} parsed but should not"),
        Err(e) => e,
    }
}

#[track_caller]
fn amc_err(name: &str) -> FormatError {
    match read_amc(&fixture(name), &tiny_asf(), &strict()) {
        Ok(_) => panic!("{name} parsed but should not"),
        Err(e) => e,
    }
}

/// Default read options but for the limits `set` changes.
fn limited(set: impl FnOnce(&mut Limits)) -> ReadOptions {
    let mut limits = Limits::default();
    set(&mut limits);
    ReadOptions {
        limits,
        ..ReadOptions::default()
    }
}

#[track_caller]
fn bvh_strict_err(name: &str) -> FormatError {
    bvh_err(name, &strict())
}

/// A test that reading fixture `$file` with `$read` fails at `$line`, the error
/// naming the file and holding every needle.
macro_rules! bad_case {
    ($read:ident; $test:ident, $file:literal, $line:expr, $($needle:literal),+) => {
        #[test]
        fn $test() {
            check($read($file), $file, $line, &[$($needle),+]);
        }
    };
}

macro_rules! bvh_case {
    ($($case:tt)*) => { bad_case!(bvh_strict_err; $($case)*); };
}

bvh_case!(
    bvh_truncated_hierarchy,
    "truncated_hierarchy.bvh",
    10,
    "expected `OFFSET`",
    "found end of file"
);
bvh_case!(
    bvh_bad_channel_name,
    "bad_channel.bvh",
    9,
    "column 24",
    "expected a channel name",
    "`Xrotaton`"
);
bvh_case!(
    bvh_too_few_values,
    "wrong_value_count.bvh",
    20,
    "expected 9 values",
    "found 8"
);
bvh_case!(
    bvh_too_many_values,
    "too_many_values.bvh",
    19,
    "expected 9 values",
    "found 10"
);
bvh_case!(
    bvh_nan,
    "nan.bvh",
    20,
    "column 10",
    "expected a finite number",
    "`NaN`"
);
bvh_case!(bvh_inf, "inf.bvh", 19, "expected a finite number", "`-inf`");
bvh_case!(
    bvh_frames_mismatch,
    "frames_mismatch.bvh",
    17,
    "expected 3 frames",
    "found 2"
);
bvh_case!(
    bvh_hostile_frames,
    "hostile_frames.bvh",
    17,
    "max_frames",
    "5000000",
    "999999999"
);
bvh_case!(
    bvh_non_numeric_offset,
    "non_numeric.bvh",
    8,
    "expected a number (OFFSET y)",
    "`ten`"
);
bvh_case!(
    bvh_negative_frame_time,
    "negative_frame_time.bvh",
    18,
    "expected a positive frame time",
    "`-0.0333333`"
);
bvh_case!(
    bvh_zero_frame_time,
    "zero_frame_time.bvh",
    18,
    "expected a positive frame time",
    "`0`"
);
bvh_case!(
    bvh_duplicate_joint,
    "duplicate_joint.bvh",
    6,
    "unique joint name",
    "`Hips`"
);
bvh_case!(
    bvh_extra_brace,
    "extra_brace.bvh",
    16,
    "expected `MOTION`",
    "found `}`"
);
bvh_case!(
    bvh_missing_brace,
    "missing_brace.bvh",
    15,
    "or `}`",
    "found `MOTION`"
);
bvh_case!(
    bvh_empty_file,
    "empty.bvh",
    1,
    "expected `HIERARCHY`",
    "found end of file"
);
bvh_case!(
    bvh_negative_frames,
    "negative_frames.bvh",
    17,
    "non-negative integer (frame count)",
    "`-5`"
);
bvh_case!(
    bvh_too_many_channels,
    "too_many_channels.bvh",
    9,
    "max_channels_per_joint",
    "at most 6",
    "found 7"
);
bvh_case!(
    bvh_two_roots,
    "two_roots.bvh",
    16,
    "expected `MOTION`",
    "`ROOT`"
);
bvh_case!(bvh_binary_garbage, "garbage.bvh", 1, "expected `HIERARCHY`");

#[test]
fn bvh_valid_fixtures_parse() {
    let a = read_bvh(&fixture("valid.bvh"), &strict()).unwrap();
    let b = read_bvh(&fixture("crlf_valid.bvh"), &strict()).unwrap();
    assert_eq!(a.motion.n_frames, 2);
    assert_eq!(b.motion.n_frames, 2);
    assert_eq!(a.skeleton, b.skeleton);
    assert_eq!(a.motion.rotations[0], b.motion.rotations[0]);
    assert_eq!(a.skeleton.joints.len(), 3);
}

#[test]
fn bvh_lenient_accepts_frame_mismatch_and_duplicates() {
    let t = read_bvh(&fixture("frames_mismatch.bvh"), &lenient()).unwrap();
    assert_eq!(t.motion.n_frames, 2);
    assert_eq!(t.motion.rotations.len(), 2 * 3);
    let t = read_bvh(&fixture("duplicate_joint.bvh"), &lenient()).unwrap();
    assert_eq!(t.skeleton.joints[1].name, "Hips");
    // A truncated last frame line is dropped in lenient mode only.
    let t = read_bvh(&fixture("wrong_value_count.bvh"), &lenient()).unwrap();
    assert_eq!(t.motion.n_frames, 1);
    // Hostile claim with lenient: still a limit error, never an allocation.
    check(
        bvh_err("hostile_frames.bvh", &lenient()),
        "hostile_frames.bvh",
        17,
        &["max_frames"],
    );
}

#[test]
fn bvh_large_claim_under_limit_does_not_preallocate() {
    // 4,000,000 frames claimed (under max_frames) but one present.
    let src = std::fs::read_to_string(fixture("valid.bvh"))
        .unwrap()
        .replace("Frames: 2", "Frames: 4000000");
    let e = parse_bvh(src.as_bytes(), "claim.bvh", &strict()).unwrap_err();
    check(e, "claim.bvh", 17, &["expected 4000000 frames", "found 2"]);
    let t = parse_bvh(src.as_bytes(), "claim.bvh", &lenient()).unwrap();
    assert!(t.motion.rotations.capacity() < 1000);
}

/// 10^6 sibling joints: stops at `max_joints` without building them all.
#[test]
fn bvh_million_joints_flat() {
    let mut src = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for k in 0..1_000_000 {
        src.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 0 0\n}}\n"));
    }
    src.push_str("}\nMOTION\nFrames: 0\nFrame Time: 0.01\n");
    let e = parse_bvh(src.as_bytes(), "flat.bvh", &strict()).unwrap_err();
    // Joint 4096 (the 4097th) starts at line 5 + 4095 * 4 + 1.
    check(
        e,
        "flat.bvh",
        5 + 4095 * 4 + 1,
        &["max_joints", "at most 4096", "found 4097"],
    );
}

/// 10^6 nested joints: no recursion, so no stack overflow; limit error.
#[test]
fn bvh_million_joints_deep() {
    let mut src = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n");
    for k in 0..1_000_000 {
        src.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 1 0\n"));
    }
    let e = parse_bvh(src.as_bytes(), "deep.bvh", &strict()).unwrap_err();
    check(e, "deep.bvh", 4 + 4095 * 3 + 1, &["max_joints"]);
}

#[test]
fn bvh_too_many_samples() {
    let opts = limited(|l| l.max_samples = 5);
    let e = read_bvh(&fixture("valid.bvh"), &opts).unwrap_err();
    check(e, "valid.bvh", 17, &["max_samples", "at most 5", "found 6"]);
}

#[test]
fn token_too_long() {
    let long = "x".repeat(10_000);
    let src = format!("HIERARCHY\nROOT {long}\n");
    let e = parse_bvh(src.as_bytes(), "long.bvh", &strict()).unwrap_err();
    check(e, "long.bvh", 2, &["max_token_len", "found 10000"]);
}

#[test]
fn file_too_big_and_missing_file() {
    let opts = limited(|l| l.max_file_bytes = 100);
    let e = read_bvh(&fixture("valid.bvh"), &opts).unwrap_err();
    check(e, "valid.bvh", 1, &["max_file_bytes", "at most 100"]);
    let e = read_bvh(&fixture("does_not_exist.bvh"), &strict()).unwrap_err();
    assert!(matches!(e, FormatError::Io { .. }));
    assert!(e.to_string().contains("does_not_exist.bvh"));
}

macro_rules! asf_case {
    ($($case:tt)*) => { bad_case!(asf_err; $($case)*); };
}

asf_case!(
    asf_missing_bonedata,
    "missing_bonedata.asf",
    18,
    "expected a `:bonedata` section"
);
asf_case!(
    asf_bad_dof,
    "bad_dof.asf",
    33,
    "column 12",
    "rotation dof",
    "`qq`"
);
asf_case!(
    asf_unknown_bone_in_hierarchy,
    "unknown_bone_hierarchy.asf",
    39,
    "unknown bone `tibiaa`"
);
asf_case!(
    asf_bad_axis_order,
    "bad_axis_order.asf",
    32,
    "an axis order",
    "`XXZ`"
);
asf_case!(
    asf_bad_length_unit,
    "bad_length_unit.asf",
    6,
    "a positive `length` unit",
    "`-2`"
);
asf_case!(
    asf_limits_mismatch,
    "limits_mismatch.asf",
    23,
    "expected 3 values",
    "found 2",
    "`femur`"
);

#[test]
fn asf_empty_and_garbage() {
    let e = parse_asf(b"", "e.asf", &strict()).unwrap_err();
    check(e, "e.asf", 1, &["`:root`"]);
    let e = parse_asf(b"\x00\xff junk\n", "g.asf", &strict()).unwrap_err();
    check(e, "g.asf", 1, &["expected a section keyword"]);
}

macro_rules! amc_case {
    ($($case:tt)*) => { bad_case!(amc_err; $($case)*); };
}

amc_case!(
    amc_unknown_bone,
    "unknown_bone.amc",
    10,
    "unknown bone `humerus`"
);
amc_case!(
    amc_frame_gap,
    "frame_gap.amc",
    8,
    "expected frame number 2",
    "found `3`"
);
amc_case!(
    amc_wrong_value_count,
    "wrong_count.amc",
    6,
    "expected 3 values",
    "`femur`",
    "found 2"
);
amc_case!(
    amc_non_numeric,
    "non_numeric.amc",
    6,
    "expected a number",
    "`x`"
);
amc_case!(
    amc_no_frame_number,
    "no_frame_number.amc",
    4,
    "expected a frame number"
);
amc_case!(amc_nan, "nan.amc", 5, "expected a finite number", "`nan`");

#[test]
fn amc_valid_fixture_with_latin1_comment() {
    let t = read_amc(&fixture("tiny.amc"), &tiny_asf(), &strict()).unwrap();
    assert_eq!(t.motion.n_frames, 2);
    // joints: root, femur, tibia, tibia_end
    assert_eq!(t.skeleton.joints.len(), 4);
    assert!((t.motion.translations[4].y - 17.5).abs() < 1e-12);
    // femur absent from frame 2 keeps frame 1's rotation
    assert_eq!(t.motion.rotations[1], t.motion.rotations[4 + 1]);
}

#[test]
fn amc_bad_fps_option() {
    let opts = ReadOptions {
        amc_fps: 0.0,
        ..ReadOptions::default()
    };
    let e = read_amc(&fixture("tiny.amc"), &tiny_asf(), &opts).unwrap_err();
    check(e, "tiny.amc", 1, &["amc_fps"]);
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn valid_bvh() -> Vec<u8> {
        std::fs::read(fixture("valid.bvh")).unwrap()
    }

    fn valid_asf() -> Vec<u8> {
        std::fs::read(fixture("tiny.asf")).unwrap()
    }

    fn valid_amc() -> Vec<u8> {
        std::fs::read(fixture("tiny.amc")).unwrap()
    }

    /// Applies byte edits: (position fraction, kind, byte).
    fn mutate(mut v: Vec<u8>, edits: &[(f64, u8, u8)]) -> Vec<u8> {
        const INTERESTING: &[&[u8]] = &[
            b"{",
            b"}",
            b"\n",
            b"\r\n",
            b" ",
            b"-",
            b"e",
            b"NaN",
            b"999999999",
            b"JOINT x\n{\n",
            b"End Site",
            b":",
            b"(",
            b")",
            b"begin\n",
            b"end\n",
            b"#",
            b"\xff",
        ];
        for &(at, kind, byte) in edits {
            let i = ((v.len() as f64) * at) as usize;
            let i = i.min(v.len());
            match kind % 4 {
                0 if i < v.len() => v[i] = byte,
                1 => v.insert(i, byte),
                2 if i < v.len() => {
                    v.remove(i);
                }
                3 => {
                    let s = INTERESTING[byte as usize % INTERESTING.len()];
                    v.splice(i..i, s.iter().copied());
                }
                _ => v.truncate(i),
            }
        }
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let asf = tiny_asf();
            let _ = parse_bvh(&bytes, "r.bvh", &strict());
            let _ = parse_bvh(&bytes, "r.bvh", &lenient());
            let _ = parse_asf(&bytes, "r.asf", &strict());
            let _ = parse_amc(&bytes, "r.amc", &asf, &strict());
        }

        #[test]
        fn mutated_valid_files_never_panic(
            edits in proptest::collection::vec((0.0f64..1.0, any::<u8>(), any::<u8>()), 1..6)
        ) {
            let asf = tiny_asf();
            for opts in [strict(), lenient()] {
                let b = mutate(valid_bvh(), &edits);
                if let Err(e) = parse_bvh(&b, "m.bvh", &opts) {
                    prop_assert!(e.to_string().contains("m.bvh"));
                }
                let a = mutate(valid_asf(), &edits);
                if let Ok(s) = parse_asf(&a, "m.asf", &opts) {
                    let _ = s.to_skeleton();
                    let _ = parse_amc(&valid_amc(), "m.amc", &s, &opts);
                }
                let m = mutate(valid_amc(), &edits);
                let _ = parse_amc(&m, "m.amc", &asf, &opts);
            }
        }
    }
}
