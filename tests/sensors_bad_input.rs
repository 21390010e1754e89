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
    let e = err(&text);
    assert!(
        e.contains("l_hand") && e.contains("r_foot") && e.contains("whole file"),
        "{e}"
    );
}

#[test]
fn frame_missing_a_sensor() {
    let text = format!(
        "{HEADER}{}{}{}",
        rows(0, &[]),
        rows(1, &["chest"]),
        rows(2, &[])
    );
    let e = err(&text);
    assert!(
        e.contains("line 21") && e.contains("frame 1") && e.contains("no row for chest"),
        "{e}"
    );
}

#[test]
fn frames_out_of_order_and_duplicates() {
    let text = format!("{HEADER}{}{}{}", rows(0, &[]), rows(2, &[]), rows(1, &[]));
    let e = err(&text);
    assert!(
        e.contains("line 36, column 1") && e.contains("increasing order") && e.contains("frame 1"),
        "{e}"
    );
    let text = format!("{HEADER}{}0\thead\t0\t0\t0\t0\t0\t0\n", rows(0, &[]));
    let e = err(&text);
    assert!(
        e.contains("line 21, column 3")
            && e.contains("duplicate")
            && e.contains("frame 0, sensor head"),
        "{e}"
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
    let e = err(&good().replacen("\t0.2\t", "\tabc\t", 1));
    assert!(e.contains("a number (z)") && e.contains("`abc`"), "{e}");
}

#[test]
fn bad_headers() {
    let e = err(&good().replace("# buyofu sensors 1", "# buyofu sensors 2"));
    assert!(
        e.contains("line 1, column 1") && e.contains("`# buyofu sensors 1`"),
        "{e}"
    );
    let e = err(&good().replace("# fps: 30\n", ""));
    assert!(e.contains("# fps: N"), "{e}");
    let e = err(&good().replace("# fps: 30", "# fps: 0"));
    assert!(
        e.contains("line 2, column 8") && e.contains("frame rate"),
        "{e}"
    );
    let e = err(&good().replace("# units: m", "# units: inch"));
    assert!(
        e.contains("line 3, column 10") && e.contains("`m`, `cm` or `mm`"),
        "{e}"
    );
    let e = err(&good().replace("ZYX deg", "ZZX deg"));
    assert!(e.contains("line 4") && e.contains("axis order"), "{e}");
    let e = err(&good().replace("ZYX deg", "ZYX grad"));
    assert!(e.contains("`deg` or `rad`"), "{e}");
    let e = err(&good().replace("azimuth", "heading"));
    assert!(
        e.contains("line 5") && e.contains("column `azimuth`"),
        "{e}"
    );
    let e = err("");
    assert!(e.contains("end of file"), "{e}");
}

#[test]
fn wrong_column_count_and_unknown_sensor() {
    let e = err(&good().replacen("\t2\n", "\n", 1));
    assert!(
        e.contains("line 6, column 1") && e.contains("expected 8 values") && e.contains("found 7"),
        "{e}"
    );
    let e = err(&good().replacen("\t2\n", "\t2\t9\n", 1));
    assert!(e.contains("line 6, column") && e.contains("found 9"), "{e}");
    let e = err(&good().replace("\tr_forearm\t", "\tright_forearm\t"));
    assert!(
        e.contains("unknown sensor `right_forearm`") && e.contains("--sensor-map"),
        "{e}"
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
    let e = err(&text);
    assert!(e.contains("missing frames"), "{e}");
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
