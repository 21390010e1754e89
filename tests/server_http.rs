//! `buyofu serve` over HTTP: every endpoint (against the CLI's JSON for the same
//! database), every error status, the limits, a panic, read-only behaviour,
//! changes made by other processes and imports never seen half-done. The
//! server is the binary itself (`serve --json --addr 127.0.0.1:0`), spoken to
//! with a std TcpStream client (tests/common/http.rs).

mod common;
#[path = "common/http.rs"]
mod http;

use common::*;
use http::{enc, get, get_with, raw};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

const NAMES: &[&str] = &[
    "walk left",
    "raise right",
    "walk right",
    "raise left",
    "walk left",
    "raise right",
];

/// A running `buyofu serve`, killed when dropped.
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve_with(db: &Path, args: &[&str], env: &[(&str, &str)]) -> Server {
    let mut cmd = bin();
    cmd.arg("--db")
        .arg(db)
        .args(["serve", "--addr", "127.0.0.1:0", "--json"])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let v: Value = serde_json::from_str(&line)
        .unwrap_or_else(|e| panic!("first stdout line is not JSON ({e}): {line:?}"));
    let url = v["url"].as_str().unwrap();
    let addr: SocketAddr = url.trim_start_matches("http://").parse().unwrap();
    assert!(addr.ip().is_loopback() && addr.port() != 0, "{url}");
    Server { child, addr }
}

fn serve(db: &Path) -> Server {
    serve_with(db, &[], &[])
}

fn cli_json(db: &Path, args: &[&str]) -> Value {
    let o = bin().arg("--db").arg(db).args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The search object without its timings (the only fields that differ run to run).
fn untimed(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    o.remove("took_ms");
    o.remove("load_ms");
    if let Some(r) = o.get_mut("refine").and_then(Value::as_object_mut) {
        r.remove("ms");
    }
    v
}

/// A JSON array of strings.
fn strings(v: &Value) -> Vec<&str> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect()
}

fn trained(dir: &Path) -> PathBuf {
    trained_db_named(dir, "t", NAMES, 40)
}

fn assert_error(addr: SocketAddr, path: &str, status: u16, needle: &str) {
    let r = get(addr, path);
    assert_eq!(r.status, status, "{path}: {}", r.text());
    assert_eq!(r.header("content-type"), Some("application/json"), "{path}");
    let msg = r.json()["error"].as_str().unwrap_or("").to_string();
    assert!(
        msg.contains(needle),
        "{path}: error `{msg}` lacks `{needle}`"
    );
}

#[test]
fn every_endpoint_answers_as_the_cli_does() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let s = serve(&db);

    let api = get(s.addr, "/api/search?q=walk+left&top=3&explain=1");
    assert_eq!(api.status, 200, "{}", api.text());
    let cli = cli_json(
        &db,
        &["search", "walk left", "--top", "3", "--explain", "--json"],
    );
    assert_eq!(untimed(api.json()), untimed(cli));
    assert!(!api.json()["hits"].as_array().unwrap().is_empty());

    let api = get(
        s.addr,
        &format!(
            "/api/search?q={}&part=legs&source=manual&in=base&top=2",
            enc("raise right")
        ),
    );
    let cli = cli_json(
        &db,
        &[
            "search",
            "raise right",
            "--part",
            "legs",
            "--source",
            "manual",
            "--in",
            "base",
            "--top",
            "2",
            "--json",
        ],
    );
    assert_eq!(untimed(api.json()), untimed(cli));

    // "More like this": the `search --like ID --json` object, the motion left out.
    let api = get(s.addr, "/api/search?like=2&top=4&explain=1");
    assert_eq!(api.status, 200, "{}", api.text());
    let cli = cli_json(
        &db,
        &["search", "--like", "2", "--top", "4", "--explain", "--json"],
    );
    assert_eq!(untimed(api.json()), untimed(cli));
    let liked = api.json();
    assert_eq!(liked["like"]["motion"], 2);
    let hits = liked["hits"].as_array().unwrap();
    assert!(
        !hits.is_empty() && hits.iter().all(|h| h["motion"] != 2),
        "{liked}"
    );

    assert_eq!(
        get(s.addr, "/api/motions/2").json(),
        cli_json(&db, &["show", "2", "--json"])
    );
    assert_eq!(
        get(s.addr, "/api/collections").json(),
        cli_json(&db, &["list", "--json"])
    );
    assert_eq!(
        get(s.addr, "/api/vocabulary").json(),
        cli_json(&db, &["words", "--json"])
    );
    assert_eq!(
        get(s.addr, "/api/vocabulary?part=head").json(),
        cli_json(&db, &["words", "--part", "head", "--json"])
    );

    // Frames: the standard body, metres, y up, one entry per frame of the motion.
    let show = cli_json(&db, &["show", "1", "--json"]);
    let n = (show["motion"]["end_frame"].as_i64().unwrap()
        - show["motion"]["start_frame"].as_i64().unwrap()
        + 1) as usize;
    let f = get(s.addr, "/api/motions/1/frames").json();
    assert_eq!(f["fps"].as_f64(), Some(30.0));
    let points = strings(&f["points"]);
    assert_eq!(points.len(), 20);
    assert_eq!(f["bones"].as_array().unwrap().len(), 19);
    let frames = f["frames"].as_array().unwrap();
    assert_eq!(frames.len(), n);
    let at = |fr: &Value, name: &str| -> [f64; 3] {
        let i = points.iter().position(|p| *p == name).unwrap();
        let p = &fr[i];
        [
            p[0].as_f64().unwrap(),
            p[1].as_f64().unwrap(),
            p[2].as_f64().unwrap(),
        ]
    };
    for fr in frames {
        assert_eq!(fr.as_array().unwrap().len(), 20);
        let height = at(fr, "head_top")[1] - at(fr, "l_ankle")[1].min(at(fr, "r_ankle")[1]);
        assert!(
            (1.0..2.5).contains(&height),
            "y up, metres: head top {height} m above the ankles"
        );
    }
    // A lower rate: every 3rd frame at 10 fps.
    let f10 = get(s.addr, "/api/motions/1/frames?fps=10").json();
    assert_eq!(f10["fps"].as_f64(), Some(10.0));
    assert_eq!(f10["frames"].as_array().unwrap().len(), n.div_ceil(3));
    assert_eq!(f10["frames"][1], frames[3]);

    // The source skeleton: the file's own joints (End Sites included), metres.
    let src = get(s.addr, "/api/motions/1/frames?skeleton=source").json();
    assert_eq!(src["skeleton"], "source");
    let names = strings(&src["points"]);
    assert_eq!(names[0], "Hips");
    assert!(names.contains(&"Hand_L"), "{names:?}");
    assert_eq!(src["bones"].as_array().unwrap().len(), names.len() - 1);
    assert_eq!(src["frames"].as_array().unwrap().len(), n);
    let hips_y = src["frames"][0][0][1].as_f64().unwrap();
    assert!((0.3..2.0).contains(&hips_y), "hips {hips_y} m high");

    // The BVH download is the CLI's export, byte for byte.
    let out = dir.path().join("m1.bvh");
    let o = bin()
        .arg("--db")
        .arg(&db)
        .args(["export", "1"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let r = get(s.addr, "/api/motions/1/export.bvh");
    assert_eq!(r.status, 200);
    assert_eq!(r.body, std::fs::read(&out).unwrap());
    assert!(
        r.header("content-disposition")
            .unwrap()
            .contains("motion_1.bvh")
    );
    let out = dir.path().join("m1s.bvh");
    let o = bin()
        .arg("--db")
        .arg(&db)
        .args(["export", "1", "--from-source"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        get(s.addr, "/api/motions/1/export.bvh?skeleton=source").body,
        std::fs::read(&out).unwrap()
    );

    // The timeline holds the take's motions with their frames.
    let take = show["take"]["id"].as_i64().unwrap();
    let t = get(s.addr, &format!("/api/takes/{take}/timeline")).json();
    assert_eq!(t["take"]["id"].as_i64(), Some(take));
    let ms = t["motions"].as_array().unwrap();
    assert!(
        ms.iter()
            .any(|m| m["motion"] == 1 && m["end_frame"] == show["motion"]["end_frame"])
    );

    let st = get(s.addr, "/api/status").json();
    assert_eq!(st["ready"], true, "{st}");
    assert_eq!(st["takes"].as_u64(), Some(NAMES.len() as u64));

    // The page and its assets, from the binary, with a same-origin-only policy.
    let page = get(s.addr, "/");
    assert_eq!(page.status, 200);
    assert!(
        page.header("content-type")
            .unwrap()
            .starts_with("text/html")
    );
    assert!(
        page.header("content-security-policy")
            .unwrap()
            .contains("default-src 'self'")
    );
    assert!(page.text().contains("/app.js") && !page.text().contains("https://"));
    assert!(get(s.addr, "/app.js").text().contains("buyofuCheck"));
    assert!(
        get(s.addr, "/app.css")
            .header("content-type")
            .unwrap()
            .starts_with("text/css")
    );
}

#[test]
fn frames_are_compressed_on_the_wire() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(dir.path(), "t", NAMES, 150);
    let s = serve(&db);
    let plain = get(s.addr, "/api/motions/1/frames");
    let gz = get_with(s.addr, "/api/motions/1/frames", &["Accept-Encoding: gzip"]);
    assert_eq!(gz.header("content-encoding"), Some("gzip"));
    assert!(plain.header("content-encoding").is_none());
    eprintln!(
        "frames of a 150-frame (5 s at 30 fps) motion: {} bytes plain, {} bytes gzip on the wire",
        plain.body.len(),
        gz.wire_bytes
    );
    assert!(
        gz.wire_bytes * 2 < plain.body.len(),
        "{} vs {}",
        gz.wire_bytes,
        plain.body.len()
    );
}

#[test]
fn errors_are_json_with_400_404_and_503() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let s = serve(&db);
    for (path, needle) in [
        ("/api/search", "missing `q`"),
        ("/api/search?q=walk&like=2", "exclude each other"),
        ("/api/search?like=two", "whole number"),
        ("/api/search?like=-1", "whole number"),
        ("/api/search?like=2&like=3", "given 2 times"),
        ("/api/search?q=", "empty"),
        ("/api/search?q=walk&top=0", "`top`"),
        ("/api/search?q=walk&top=100000", "`top`"),
        ("/api/search?q=walk&top=ten", "`top`"),
        ("/api/search?q=walk&part=nose", "`part`"),
        ("/api/search?q=walk&source=some", "`source`"),
        ("/api/search?q=walk&explain=maybe", "`explain`"),
        (
            "/api/search?q=walk&in=nosuch",
            "no collection named `nosuch`",
        ),
        (
            "/api/search?q=walk&colour=red",
            "unknown parameter `colour`",
        ),
        ("/api/search?q=walk&q=run", "given 2 times"),
        ("/api/search?q=%zzwalk", "percent-escape"),
        ("/api/search?q=%ff", "UTF-8"),
        ("/api/motions/abc", "whole number"),
        ("/api/motions/-3", "whole number"),
        ("/api/motions/1?x=1", "unknown parameter"),
        ("/api/motions/1/frames?skeleton=bones", "`skeleton`"),
        ("/api/motions/1/frames?fps=0", "`fps`"),
        ("/api/motions/1/export.bvh?skeleton=x", "`skeleton`"),
        ("/api/takes/x/timeline", "whole number"),
        ("/api/vocabulary?part=tail", "`part`"),
        ("/api/collections?all=1", "unknown parameter"),
    ] {
        assert_error(s.addr, path, 400, needle);
    }
    for (path, needle) in [
        ("/api/motions/999999", "no basic motion with id 999999"),
        ("/api/search?like=999999", "999999"),
        ("/api/motions/999999/frames", "999999"),
        ("/api/motions/999999/export.bvh", "999999"),
        ("/api/takes/999999/timeline", "no take with id 999999"),
        ("/api/nothing", "no such page"),
        ("/etc/passwd", "no such page"),
    ] {
        assert_error(s.addr, path, 404, needle);
    }

    // Imported but not trained: searches and the vocabulary are 503, reads work.
    let untrained = dir.path().join("untrained.db");
    let o = bin()
        .arg("--db")
        .arg(&untrained)
        .args(["import", "--collection", "base"])
        .arg(dir.path().join("base"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let u = serve(&untrained);
    assert_error(u.addr, "/api/search?q=walk", 503, "buyofu train");
    assert_error(u.addr, "/api/vocabulary", 503, "buyofu train");
    assert_eq!(get(u.addr, "/api/motions/1").status, 200);
    let st = get(u.addr, "/api/status").json();
    assert_eq!(st["ready"], false);
    assert!(
        st["message"].as_str().unwrap().contains("buyofu train"),
        "{st}"
    );

    // No database at all: 503 everywhere, and the status says what to run.
    let missing = dir.path().join("none.db");
    let m = serve(&missing);
    assert_error(m.addr, "/api/search?q=walk", 503, "import");
    assert_error(m.addr, "/api/collections", 503, "import");
    let st = get(m.addr, "/api/status").json();
    assert_eq!(st["ready"], false);
    assert!(st["message"].as_str().unwrap().contains("import"), "{st}");
    assert!(!missing.exists(), "serving must not create the database");
}

#[test]
fn limits_on_query_top_size_and_malformed_requests() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let s = serve(&db);
    let long = "walk ".repeat(120);
    assert_error(
        s.addr,
        &format!("/api/search?q={}", enc(&long)),
        400,
        "at most 512",
    );
    let huge = format!("/api/search?q=walk&pad={}", "x".repeat(5000));
    assert_error(s.addr, &huge, 400, "at most 4096");
    assert_error(s.addr, "/api/search?q=walk&top=501", 400, "from 1 to 500");
    assert_eq!(get(s.addr, "/api/search?q=walk&top=500").status, 200);
    let many: String = (0..40).map(|i| format!("&in=c{i}")).collect();
    assert_error(
        s.addr,
        &format!("/api/search?q=walk{many}"),
        400,
        "at most 32",
    );

    // A body larger than the limit is refused with 413, from its length alone.
    let req = "GET /api/status HTTP/1.1\r\nHost: t\r\nConnection: close\r\nContent-Length: 100000\r\n\r\n";
    let r = raw(s.addr, req.as_bytes()).unwrap();
    assert_eq!(r.status, 413);
    // Not HTTP at all: a 400 (and the server goes on).
    let r = raw(s.addr, b"HELLO\r\n\r\n").unwrap();
    assert_eq!(r.status, 400);
    assert_eq!(get(s.addr, "/api/status").status, 200);
}

/// A request slower than the time limit is a JSON 503 (a pause point holds the read).
#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn a_request_slower_than_the_time_limit_is_a_json_503() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let slow = serve_with(
        &db,
        &["--timeout-ms", "300"],
        &[("BUYOFU_PAUSE", "serve-read=2000")],
    );
    let t0 = std::time::Instant::now();
    assert_error(
        slow.addr,
        "/api/collections",
        503,
        "longer than the server's limit of 300 ms",
    );
    assert!(
        t0.elapsed().as_millis() < 1900,
        "answered after {:?}",
        t0.elapsed()
    );
}

#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn a_panicking_handler_is_a_500_and_the_server_stays_up() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let s = serve_with(&db, &[], &[("BUYOFU_FAILPOINT", "serve-panic=1")]);
    for _ in 0..3 {
        assert_error(s.addr, "/api/motions/1", 500, "panic");
        assert_eq!(get(s.addr, "/api/motions/2").status, 200);
    }
    assert_eq!(get(s.addr, "/api/search?q=walk+left").status, 200);
}

/// A word search panicking in its lane is a 500, and the lanes go on: more
/// panics than there are lanes, each followed by a search that answers.
#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn a_panicking_search_is_a_500_and_its_lane_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let s = serve_with(&db, &[], &[("BUYOFU_FAILPOINT", "serve-search-panic=7")]);
    let lanes = get(s.addr, "/api/status").json()["search_lanes"]
        .as_u64()
        .expect("search_lanes");
    assert!(lanes >= 1);
    for _ in 0..lanes + 2 {
        assert_error(s.addr, "/api/search?q=walk+left&top=7", 500, "panic");
        let r = get(s.addr, "/api/search?q=walk+left&top=5");
        assert_eq!(r.status, 200, "{}", r.text());
        assert_eq!(r.json()["hits"].as_array().map(Vec::len), Some(5));
    }
}

/// "More like this" loads the part's gallery once per committed state and
/// answers later queries from it, exactly as the CLI answers them; after
/// another process commits, the next query loads the new state's gallery and
/// answers as the CLI does on it (a kept gallery of the old state would give
/// the removed take's motions, or fail on them).
#[test]
fn more_like_this_gallery_is_kept_per_committed_state() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let s = serve(&db);
    let loads = |s: &Server| get(s.addr, "/api/status").json()["like_galleries_loaded"].clone();
    assert_eq!(loads(&s), 0);
    let like = |s: &Server, id: i64| {
        let r = get(s.addr, &format!("/api/search?like={id}&top=5&explain=1"));
        assert_eq!(r.status, 200, "{}", r.text());
        untimed(r.json())
    };
    let cli = |id: i64| {
        untimed(cli_json(
            &db,
            &[
                "search",
                "--like",
                &id.to_string(),
                "--top",
                "5",
                "--explain",
                "--json",
            ],
        ))
    };
    assert_eq!(like(&s, 2), cli(2));
    assert_eq!(like(&s, 3), cli(3));
    assert_eq!(like(&s, 2), cli(2));
    assert_eq!(loads(&s), 1, "one gallery for three queries of one state");
    // Another process removes the take of motion 3: the next query sees it gone.
    let take = cli_json(&db, &["show", "3", "--json"])["take"]["id"].clone();
    let o = bin()
        .arg("--db")
        .arg(&db)
        .args(["remove", "--take", &take.to_string()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after = like(&s, 2);
    assert_eq!(after, cli(2));
    assert_eq!(loads(&s), 2);
    assert!(
        after["hits"]
            .as_array()
            .unwrap()
            .iter()
            .all(|h| h["take"] != take),
        "a hit of the removed take {take}: {after}"
    );
}

#[test]
fn serving_never_writes_and_sees_other_processes_commits() {
    let dir = tempfile::tempdir().unwrap();
    let takes = write_takes(&dir.path().join("base"), NAMES.len(), 40);
    let labels = dir.path().join("l.tsv");
    let l: String = takes
        .iter()
        .zip(NAMES)
        .map(|(t, n)| {
            format!(
                "{}\t0\t39\twhole\t{n}\n",
                t.file_stem().unwrap().to_str().unwrap()
            )
        })
        .collect();
    std::fs::write(&labels, l).unwrap();
    let db = dir.path().join("live.db");
    let o = bin()
        .arg("--db")
        .arg(&db)
        .args(["import", "--collection", "base", "--labels"])
        .arg(&labels)
        .arg(dir.path().join("base"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let s = serve(&db);
    let before = (fingerprint(&db), std::fs::read(&db).unwrap());
    assert_error(s.addr, "/api/search?q=walk+left", 503, "buyofu train");
    for p in [
        "/api/status",
        "/api/collections",
        "/api/motions/1",
        "/api/motions/1/frames",
        "/api/takes/1/timeline",
        "/api/motions/1/export.bvh",
    ] {
        assert_eq!(get(s.addr, p).status, 200, "{p}");
    }
    assert_eq!(
        before,
        (fingerprint(&db), std::fs::read(&db).unwrap()),
        "the server wrote to the database"
    );

    // Another process trains: the next request sees the model.
    let o = bin().arg("--db").arg(&db).arg("train").output().unwrap();
    assert!(o.status.success());
    let r = get(s.addr, "/api/search?q=walk+left");
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(
        get(s.addr, "/api/vocabulary").json(),
        cli_json(&db, &["words", "--json"])
    );

    // An import of 4 takes, paused after each take inside its one transaction:
    // every answer meanwhile holds the old takes or all the new ones, never some.
    let more = write_takes(&dir.path().join("more"), 4, 40);
    assert_eq!(more.len(), 4);
    let mut imp = bin()
        .arg("--db")
        .arg(&db)
        .args(["import", "--collection", "more"])
        .arg(dir.path().join("more"))
        .env("BUYOFU_PAUSE", "import-take=300")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let base = NAMES.len() as u64;
    let mut seen = std::collections::BTreeSet::new();
    let t0 = std::time::Instant::now();
    loop {
        let done = imp.try_wait().unwrap().is_some();
        let st = get(s.addr, "/api/status").json();
        let n = st["takes"].as_u64().unwrap();
        assert!(
            n == base || n == base + 4,
            "half an import served: {n} takes ({st})"
        );
        seen.insert(n);
        if done || t0.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(imp.wait().unwrap().success());
    assert_eq!(
        get(s.addr, "/api/status").json()["takes"].as_u64(),
        Some(base + 4)
    );
    assert!(
        seen.contains(&base),
        "the import's open transaction was never observed: {seen:?}"
    );
}

#[test]
fn serve_arguments_loopback_warning_and_bad_addresses() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("x.db");
    let mut child = bin()
        .arg("--db")
        .arg(&db)
        .args(["serve", "--addr", "0.0.0.0:0", "--public", "--json"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    let v: Value = serde_json::from_str(&line).unwrap();
    assert!(
        v["url"].as_str().unwrap().starts_with("http://127.0.0.1:"),
        "{line}"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning") && err.contains("not loopback"),
        "{err}"
    );
    // The port bound, not the 0 asked for.
    let port = v["url"].as_str().unwrap().rsplit(':').next().unwrap();
    assert!(
        port != "0" && err.contains(&format!("0.0.0.0:{port},")),
        "{err}"
    );

    for bad in ["nonsense", "127.0.0.1:99999", "127.0.0.1"] {
        let o = bin()
            .arg("--db")
            .arg(&db)
            .args(["serve", "--addr", bad])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let o = bin().args(["serve", "--timeout-ms", "5"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// `GET /api/takes/{id}/suggest` answers what `buyofu suggest --json` prints for
/// the same span; a span outside the take and a missing frame are 400s.
#[test]
fn suggest_answers_as_the_cli_does() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained(dir.path());
    let motions = cli_json(&db, &["motions", "--json"]);
    let m = motions["motions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["source"] == "manual" && m["name"].is_string())
        .unwrap()
        .clone();
    let (take, a, b) = (&m["take"], &m["start_frame"], &m["end_frame"]);
    let s = serve(&db);
    let r = get(
        s.addr,
        &format!("/api/takes/{take}/suggest?start_frame={a}&end_frame={b}"),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let cli = cli_json(
        &db,
        &[
            "suggest",
            &take.to_string(),
            &a.to_string(),
            &b.to_string(),
            "--json",
        ],
    );
    assert_eq!(r.json(), cli);
    assert!(!cli["names"].as_array().unwrap().is_empty(), "{cli}");
    assert_error(
        s.addr,
        &format!("/api/takes/{take}/suggest?start_frame=5&end_frame=100000"),
        400,
        "end_frame",
    );
    assert_error(
        s.addr,
        &format!("/api/takes/{take}/suggest?start_frame=5"),
        400,
        "end_frame",
    );
}
