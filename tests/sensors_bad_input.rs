//! Bad sensor files get clear errors (file, line, column, what was expected),
//! never panics. Fixtures are generated here from one good file.

use buyofu::formats::sensors::{Segment, SensorMap, parse_sensors, read_sensors};
use buyofu::formats::{FormatError, Limits, ReadOptions};

const HEADER: &str = "# buyofu sensors 1\n# fps: 30\n# units: m\n# euler: ZYX deg\nframe\tsensor\tx\ty\tz\tazimuth\televation\troll\n";

fn rows(frame: u64, skip: &[&str]) -> String {
    let mut s = String::new();
    for seg in Segment::ALL {
        if skip.contains(&seg.name()) {
            continue;
        }
        s.push_str(&format!(
            "{frame}\t{}\t0.1\t1.0\t0.2\t10\t-5\t2\n",
            seg.name()
        ));
    }
    s
}

fn good() -> String {
    format!("{HEADER}{}{}{}", rows(0, &[]), rows(1, &[]), rows(2, &[]))
}

fn parse(text: &str) -> Result<buyofu::formats::sensors::SensorTake, FormatError> {
    parse_sensors(
        text.as_bytes(),
        "bad.tsv",
        &SensorMap::default(),
        &ReadOptions::default(),
    )
}

fn err(text: &str) -> String {
    let e = parse(text).expect_err("should fail");
    let s = e.to_string();
    assert!(s.starts_with("bad.tsv: "), "{s}");
    s
}

/// Asserts that `text` fails to parse with an error holding every needle.
#[track_caller]
fn err_has(text: &str, needles: &[&str]) {
    let e = err(text);
    for n in needles {
        assert!(e.contains(n), "no {n:?} in: {e}");
    }
}

#[test]
fn good_file_reads() {
    let t = parse(&good()).unwrap();
    assert_eq!((t.n_frames, t.fps), (3, 30.0));
    let cm = good().replace("# units: m", "# units: cm");
    assert!((parse(&cm).unwrap().position(0, Segment::Head).y - 0.01).abs() < 1e-12);
    let rad = good().replace("ZYX deg", "XYZ rad");
    assert!(parse(&rad).is_ok());
}

#[test]
fn missing_sensors_are_named() {
    let text = format!(
        "{HEADER}{}{}",
        rows(0, &["l_hand", "r_foot"]),
        rows(1, &["l_hand", "r_foot"])
    );
    err_has(&text, &["l_hand", "r_foot", "whole file"]);
}

#[test]
fn frame_missing_a_sensor() {
    let text = format!(
        "{HEADER}{}{}{}",
        rows(0, &[]),
        rows(1, &["chest"]),
        rows(2, &[])
    );
    err_has(&text, &["line 21", "frame 1", "no row for chest"]);
}

#[test]
fn frames_out_of_order_and_duplicates() {
    let text = format!("{HEADER}{}{}{}", rows(0, &[]), rows(2, &[]), rows(1, &[]));
    err_has(&text, &["line 36, column 1", "increasing order", "frame 1"]);
    let text = format!("{HEADER}{}0\thead\t0\t0\t0\t0\t0\t0\n", rows(0, &[]));
    err_has(
        &text,
        &["line 21, column 3", "duplicate", "frame 0, sensor head"],
    );
}

#[test]
fn non_finite_values() {
    for bad in ["nan", "inf", "-inf", "1e999"] {
        let text = good().replacen("\t0.2\t", &format!("\t{bad}\t"), 1);
        let e = err(&text);
        assert!(
            e.contains("line 6, column") && e.contains("finite"),
            "{bad}: {e}"
        );
    }
    err_has(
        &good().replacen("\t0.2\t", "\tabc\t", 1),
        &["a number (z)", "`abc`"],
    );
}

#[test]
fn bad_headers() {
    let cases: [(&str, &str, &[&str]); 7] = [
        (
            "# buyofu sensors 1",
            "# buyofu sensors 2",
            &["line 1, column 1", "`# buyofu sensors 1`"],
        ),
        ("# fps: 30\n", "", &["# fps: N"]),
        ("# fps: 30", "# fps: 0", &["line 2, column 8", "frame rate"]),
        (
            "# units: m",
            "# units: inch",
            &["line 3, column 10", "`m`, `cm` or `mm`"],
        ),
        ("ZYX deg", "ZZX deg", &["line 4", "axis order"]),
        ("ZYX deg", "ZYX grad", &["`deg` or `rad`"]),
        ("azimuth", "heading", &["line 5", "column `azimuth`"]),
    ];
    for (from, to, needles) in cases {
        err_has(&good().replace(from, to), needles);
    }
    err_has("", &["end of file"]);
}

#[test]
fn wrong_column_count_and_unknown_sensor() {
    err_has(
        &good().replacen("\t2\n", "\n", 1),
        &["line 6, column 1", "expected 8 values", "found 7"],
    );
    err_has(
        &good().replacen("\t2\n", "\t2\t9\n", 1),
        &["line 6, column", "found 9"],
    );
    err_has(
        &good().replace("\tr_forearm\t", "\tright_forearm\t"),
        &["unknown sensor `right_forearm`", "--sensor-map"],
    );
    // A sensor map renames it.
    let map =
        SensorMap::from_toml("[sensors]\nright_forearm = \"r_forearm\"\n", "map.toml").unwrap();
    let text = good().replace("\tr_forearm\t", "\tright_forearm\t");
    assert!(parse_sensors(text.as_bytes(), "x", &map, &ReadOptions::default()).is_ok());
    let e = SensorMap::from_toml("[sensors]\na = \"elbow\"\n", "map.toml").unwrap_err();
    assert!(
        e.contains("map.toml") && e.contains("r_forearm") && e.contains("`elbow`"),
        "{e}"
    );
}

#[test]
fn limits_and_gaps() {
    // A frame-number jump claims many frames: refused, nothing allocated from it.
    let text = format!("{HEADER}{}{}", rows(0, &[]), rows(4_000_000_000, &[]));
    err_has(&text, &["missing frames"]);
    let opts = ReadOptions {
        limits: Limits {
            max_frames: 2,
            ..Limits::default()
        },
        ..ReadOptions::default()
    };
    let e = parse_sensors(good().as_bytes(), "bad.tsv", &SensorMap::default(), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_frames"), "{e}");
    let e = read_sensors(
        std::path::Path::new("/nonexistent/x.tsv"),
        &SensorMap::default(),
        &ReadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("cannot read"), "{e}");
}

#[test]
fn never_panics_on_truncations_and_garbage() {
    let g = good();
    let bytes = g.as_bytes();
    for cut in 0..bytes.len() {
        let _ = parse_sensors(
            &bytes[..cut],
            "t",
            &SensorMap::default(),
            &ReadOptions::default(),
        );
    }
    let mut junk = bytes.to_vec();
    for i in (0..junk.len()).step_by(7) {
        junk[i] = junk[i].wrapping_mul(31).wrapping_add(0x80);
        let _ = parse_sensors(&junk, "t", &SensorMap::default(), &ReadOptions::default());
    }
}
