//! `buyofu serve --allow-writes`: labels and training over HTTP, and the guard
//! around them. Every status (201, 200, 202, 400, 401, 403, 404, 405, 409,
//! 421, 429) is checked, and every refused request against a fingerprint of
//! the database taken before it: a refused request changes nothing.

mod common;
#[path = "common/http.rs"]
mod http;

use common::*;
use http::{Response, enc, get, get_with, raw};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Stdio};

/// A running server (killed when dropped), its address and token.
struct Serving {
    child: Child,
    addr: SocketAddr,
    token: Option<String>,
}

impl Drop for Serving {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start(db: &Path, args: &[&str], env: &[(&str, &str)]) -> Serving {
    let mut cmd = bin();
    cmd.arg("--db").arg(db).args(["serve", "--json"]).args(args);
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null());
    cmd.envs(env.iter().copied());
    let mut child = cmd.spawn().unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    let v: Value = serde_json::from_str(&first).unwrap_or_else(|e| panic!("{e}: {first:?}"));
    let addr = v["url"].as_str().unwrap()["http://".len()..]
        .parse()
        .unwrap();
    let token = v["token"].as_str().map(str::to_string);
    Serving { child, addr, token }
}

/// `METHOD path` with `body` and extra header lines; `Host` is the server's
/// own unless a header line gives one.
fn send(s: &Serving, method: &str, path: &str, body: &str, headers: &[&str]) -> Response {
    let mut req = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    if !headers
        .iter()
        .any(|h| h.to_ascii_lowercase().starts_with("host:"))
    {
        req.push_str(&format!("Host: {}\r\n", s.addr));
    }
    for h in headers {
        req.push_str(h);
        req.push_str("\r\n");
    }
    req.push_str(&format!(
        "Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    ));
    raw(s.addr, req.as_bytes()).unwrap()
}

fn bearer(s: &Serving) -> String {
    format!("Authorization: Bearer {}", s.token.as_deref().unwrap())
}

/// `send` with the token.
fn authed(s: &Serving, method: &str, path: &str, body: &str) -> Response {
    send(s, method, path, body, &[&bearer(s)])
}

/// What a refused request must leave as it was.
fn print(db: &Path) -> String {
    fingerprint_with_motions(db)
}

/// A request (method, path, body, header lines) and the status and error
/// text it must get.
type Case<'a> = (&'a str, &'a str, &'a str, Vec<&'a str>, u16, &'a str);

/// `POST /api/labels` of a label `x` over frames 5..=20 of take 1.
fn add_x(s: &Serving) -> Response {
    authed(
        s,
        "POST",
        "/api/labels",
        r#"{"take":1,"start_frame":5,"end_frame":20,"name":"x"}"#,
    )
}

/// Asserts the status, a JSON `error` naming `needle`, no wildcard CORS.
fn refused(r: &Response, status: u16, needle: &str) {
    assert_eq!(r.status, status, "{}", r.text());
    let e = r.json()["error"].as_str().unwrap_or_default().to_string();
    assert!(
        e.contains(needle),
        "status {status}: `{e}` lacks `{needle}`"
    );
    assert!(r.header("access-control-allow-origin").is_none());
}

const NAMES: &[&str] = &["walk left", "raise right", "walk right", "raise left"];

#[test]
fn writes_need_the_token_the_host_and_the_origin_and_refusals_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(dir.path(), "t", NAMES, 60);
    let s = start(&db, &["--addr", "127.0.0.1:0", "--allow-writes"], &[]);
    let token = s.token.clone().expect("--allow-writes prints a token");
    assert_eq!(token.len(), 64);
    let ok_body = r#"{"take":1,"start_frame":5,"end_frame":40,"name":"spin around"}"#;
    let before = print(&db);
    let own_origin = format!("Origin: http://{}", s.addr);
    let wrong = format!("Authorization: Bearer {token}x");
    let auth = bearer(&s);
    let evil_port = format!("Host: evil.example:{}", s.addr.port());
    // Refused before anything is read: no or a wrong token, a foreign Host or Origin.
    #[rustfmt::skip]
    let guarded: &[Case] = &[
        ("POST", "/api/labels", ok_body, vec![], 401, "token"),
        ("POST", "/api/labels", ok_body, vec!["Authorization: Bearer 00"], 401, "token"),
        ("POST", "/api/labels", ok_body, vec![&wrong], 401, "token"),
        ("POST", "/api/labels", ok_body, vec![&auth, "Host: evil.example"], 421, "Host"),
        ("POST", "/api/labels", ok_body, vec![&auth, &evil_port], 421, "Host"),
        ("POST", "/api/labels", ok_body, vec![&auth, "Origin: http://evil.example"], 403, "Origin"),
        ("POST", "/api/labels", ok_body, vec![&auth, "Sec-Fetch-Site: cross-site"], 403, "another site"),
        ("POST", "/api/train", "", vec![&own_origin], 401, "token"),
        ("DELETE", "/api/labels/1", "", vec![], 401, "token"),
        ("PATCH", "/api/labels/1", r#"{"name":"x"}"#, vec![], 401, "token"),
        ("GET", "/api/status", "", vec!["Host: rebind.example"], 421, "Host"),
    ];
    let mut cases: Vec<(Response, u16, &str)> = guarded
        .iter()
        .map(|(m, p, b, h, st, n)| (send(&s, m, p, b, h), *st, *n))
        .collect();
    // Two Host lines (the server's own and a foreign one).
    cases.push((
        get_with(s.addr, "/api/status", &["Host: rebind.example"]),
        421,
        "Host",
    ));
    let n201 = format!(
        r#"{{"take":1,"start_frame":5,"end_frame":6,"name":"{}"}}"#,
        "n".repeat(201)
    );
    // Bad input with the token: 400 naming the field (404 for an unknown path id).
    #[rustfmt::skip]
    let bad: &[(&str, &str, &str, u16, &str)] = &[
        ("POST", "/api/labels", r#"{"start_frame":5,"end_frame":40,"name":"x"}"#, 400, "`take`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":40,"end_frame":5,"name":"x"}"#, 400, "`end_frame`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":5,"end_frame":5,"name":"x"}"#, 400, "`end_frame`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":5,"end_frame":60,"name":"x"}"#, 400, "`end_frame`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":-1,"end_frame":6,"name":"x"}"#, 400, "`start_frame`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":"5","end_frame":6,"name":"x"}"#, 400, "`start_frame`"),
        ("POST", "/api/labels", r#"{"take":9,"start_frame":5,"end_frame":6,"name":"x"}"#, 400, "`take`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":5,"end_frame":6,"name":"a\tb"}"#, 400, "`name`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":5,"end_frame":6,"name":" "}"#, 400, "`name`"),
        ("POST", "/api/labels", &n201, 400, "`name`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":5,"end_frame":6,"name":"x","colour":1}"#, 400, "`colour`"),
        ("POST", "/api/labels", r#"{"take":1,"start_frame":5,"end_frame":6,"name":"x","part":"tail"}"#, 400, "`part`"),
        ("POST", "/api/labels", "not json", 400, "JSON"),
        ("POST", "/api/labels", "[1]", 400, "object"),
        ("PATCH", "/api/labels/1", "{}", 400, "nothing to change"),
        ("PATCH", "/api/labels/1", r#"{"end_frame":70}"#, 400, "`end_frame`"),
        ("PATCH", "/api/labels/999", r#"{"name":"x"}"#, 404, "999"),
        ("DELETE", "/api/labels/999", "", 404, "999"),
        ("DELETE", "/api/labels/abc", "", 400, "motion id"),
        ("POST", "/api/train", r#"{"parts":1}"#, 400, "`parts`"),
    ];
    let cases: Vec<(Response, u16, &str)> = cases
        .into_iter()
        .chain(
            bad.iter()
                .map(|(m, p, b, st, n)| (authed(&s, m, p, b), *st, *n)),
        )
        .collect();
    for (i, (r, status, needle)) in cases.iter().enumerate() {
        refused(r, *status, needle);
        assert_eq!(
            print(&db),
            before,
            "case {i} ({status} {needle}) changed the database"
        );
    }
    // The unauthorised answer says how to authenticate.
    assert_eq!(cases[0].0.header("www-authenticate"), Some("Bearer"));
    // Reads need no token on loopback, from every loopback spelling.
    for host in ["localhost", "127.0.0.1", "[::1]"] {
        let host_line = format!("Host: {host}:{}", s.addr.port());
        let r = send(&s, "GET", "/api/status", "", &[&host_line]);
        assert_eq!(r.status, 200, "{host}");
        assert_eq!(r.header("referrer-policy"), Some("no-referrer"));
    }
    // Accepted: 201 with the motion, from the page's own origin.
    let r = send(
        &s,
        "POST",
        "/api/labels",
        ok_body,
        &[&bearer(&s), &own_origin, "Sec-Fetch-Site: same-origin"],
    );
    assert_eq!(r.status, 201, "{}", r.text());
    assert!(r.header("access-control-allow-origin").is_none());
    let m = r.json()["motion"].clone();
    assert_eq!(
        (
            m["take"].as_i64(),
            m["start_frame"].as_i64(),
            m["end_frame"].as_i64()
        ),
        (Some(1), Some(5), Some(40))
    );
    assert_eq!(m["name"], "spin around");
    let id = m["id"].as_i64().unwrap();
    // The same label again is a conflict, and changes nothing.
    let after = print(&db);
    refused(
        &authed(&s, "POST", "/api/labels", ok_body),
        409,
        "already has the label",
    );
    assert_eq!(print(&db), after);
    // Renamed, moved, then deleted.
    let r = authed(
        &s,
        "PATCH",
        &format!("/api/labels/{id}"),
        r#"{"name":"spin round"}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["motion"]["name"], "spin round");
    let r = authed(
        &s,
        "PATCH",
        &format!("/api/labels/{id}"),
        r#"{"start_frame":10,"end_frame":50}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["motion"]["start_frame"], 10);
    assert_eq!(cli_json(&db, &["check", "--json"])["ok"], true);
    let t = get(s.addr, "/api/takes/1/timeline").json();
    assert!(
        t["motions"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m["motion"] == id && m["name"] == "spin round")
    );
    let r = authed(&s, "DELETE", &format!("/api/labels/{id}"), "");
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["removed"]["id"], id);
    assert_eq!(cli_json(&db, &["check", "--json"])["ok"], true);
}

fn cli_json(db: &Path, args: &[&str]) -> Value {
    Cli::new().db(db).args(args).json()
}

#[test]
fn a_read_only_server_refuses_writes_and_a_public_one_needs_the_token_to_read() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(dir.path(), "t", NAMES, 40);
    let before = print(&db);
    let s = start(&db, &["--addr", "127.0.0.1:0"], &[]);
    assert!(s.token.is_none());
    let body = r#"{"take":1,"start_frame":5,"end_frame":20,"name":"x"}"#;
    refused(
        &send(&s, "POST", "/api/labels", body, &[]),
        405,
        "--allow-writes",
    );
    refused(
        &send(&s, "POST", "/api/train", "", &[]),
        405,
        "--allow-writes",
    );
    assert_eq!(print(&db), before);
    drop(s);
    let p = start(&db, &["--addr", "127.0.0.1:0", "--public"], &[]);
    assert!(p.token.is_some());
    refused(&get(p.addr, "/api/status"), 401, "token");
    refused(
        &get(p.addr, &format!("/api/search?q={}", enc("walk left"))),
        401,
        "token",
    );
    let r = get_with(p.addr, "/api/status", &[&bearer(&p)]);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(
        get(p.addr, "/").status,
        200,
        "the page itself holds no data"
    );
    // Writes are still off without --allow-writes.
    refused(
        &send(&p, "POST", "/api/labels", body, &[&bearer(&p)]),
        405,
        "--allow-writes",
    );
    assert_eq!(print(&db), before);
    // A non-loopback address needs --public.
    let err = Cli::new()
        .db(&db)
        .args(["serve", "--addr", "0.0.0.0:0"])
        .fails(2);
    assert!(err.contains("--public"), "{err}");
}

#[test]
fn a_write_meeting_another_process_write_is_refused_whole() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(dir.path(), "t", NAMES, 40);
    let s = start(
        &db,
        &[
            "--addr",
            "127.0.0.1:0",
            "--allow-writes",
            "--timeout-ms",
            "1000",
        ],
        &[],
    );
    let before = print(&db);
    let conn = rusqlite::Connection::open(&db).unwrap();
    conn.execute_batch("BEGIN IMMEDIATE").unwrap();
    let r = add_x(&s);
    refused(&r, 409, "nothing was changed");
    conn.execute_batch("ROLLBACK").unwrap();
    assert_eq!(print(&db), before);
    let r = add_x(&s);
    assert_eq!(r.status, 201, "{}", r.text());
}

#[test]
fn at_most_a_thousand_writes_a_minute() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(dir.path(), "t", NAMES, 40);
    let s = start(&db, &["--addr", "127.0.0.1:0", "--allow-writes"], &[]);
    let before = print(&db);
    for i in 0..1000 {
        let r = authed(&s, "PATCH", "/api/labels/1", "{}");
        assert_eq!(r.status, 400, "write {i}: {}", r.text());
    }
    let r = add_x(&s);
    refused(&r, 429, "1000 writes");
    assert_eq!(print(&db), before);
    // Reads go on.
    assert_eq!(get(s.addr, "/api/status").status, 200);
}

#[test]
fn training_from_the_api_runs_beside_searches_and_commits_whole() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(dir.path(), "t", NAMES, 60);
    let s = start(
        &db,
        &["--addr", "127.0.0.1:0", "--allow-writes"],
        &[("BUYOFU_PAUSE", "serve-train=1500")],
    );
    let v = get(s.addr, "/api/train").json();
    assert_eq!(v["state"], "idle");
    assert_eq!(v["labels_since_training"], 0);
    let r = authed(
        &s,
        "POST",
        "/api/labels",
        r#"{"take":2,"start_frame":10,"end_frame":50,"name":"spin around"}"#,
    );
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["motion"]["id"].clone();
    assert_eq!(get(s.addr, "/api/train").json()["labels_since_training"], 1);
    let r = authed(&s, "POST", "/api/train", "");
    assert_eq!(r.status, 202, "{}", r.text());
    assert_eq!(r.json()["state"], "running");
    refused(
        &authed(&s, "POST", "/api/train", "{}"),
        409,
        "already running",
    );
    // Searches answer from the old model meanwhile: "spin" is no word of it yet.
    let old = get(s.addr, &format!("/api/search?q={}", enc("walk left"))).json();
    assert!(!old["hits"].as_array().unwrap().is_empty());
    let spin = get(s.addr, &format!("/api/search?q={}", enc("spin around"))).json();
    assert!(
        spin["unknown_words"].as_array().unwrap().len() == 2,
        "{spin}"
    );
    let mut last = Value::Null;
    for _ in 0..600 {
        last = get(s.addr, "/api/train").json();
        if last["state"] != "running" {
            break;
        }
        assert!(last["percent"].as_f64().unwrap() <= 100.0);
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert_eq!(last["state"], "done", "{last}");
    assert_eq!(last["percent"], 100.0);
    assert_eq!(last["labels_since_training"], 0);
    let hit = get(s.addr, &format!("/api/search?q={}", enc("spin around"))).json();
    assert_eq!(hit["hits"][0]["motion"], id, "{hit}");
    assert_eq!(cli_json(&db, &["check", "--json"])["ok"], true);
}
