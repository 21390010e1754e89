//! Load test of `buyofu serve`: the search round trip on loopback with 8
//! concurrent clients (bounded request count, 127.0.0.1 only), and the wire
//! size of a 5 s clip's frames (gzip).
//!
//! The database is built here: `buyofu synth --performers P --takes T`, import,
//! train, segment (P, T from BUYOFU_BENCH_PERFORMERS / BUYOFU_BENCH_TAKES,
//! default 4 and 6: the demo's size), or BUYOFU_BENCH_DB names an existing one.
//! BUYOFU_BENCH_REQUESTS sets the number of searches (default 96),
//! BUYOFU_BENCH_CLIENTS the concurrent clients (default 8, the serve target's).
//!
//! Run: `cargo bench --bench serve_load`.

mod common;

/// The allocator the `buyofu` binary (and so its server) runs with.
#[global_allocator]
static ALLOC: buyofu::huge_pages::HugePageAlloc = buyofu::huge_pages::HugePageAlloc;
#[path = "../tests/common/http.rs"]
mod http;

use common::{env_usize, percentile};

use std::net::SocketAddr;

use std::time::Instant;

/// Concurrent clients unless BUYOFU_BENCH_CLIENTS says otherwise.
const CLIENTS: usize = 8;

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let Some(db) = common::bench_db("serve_load", env!("CARGO_BIN_EXE_buyofu"), dir.path()) else {
        return;
    };
    let addr: SocketAddr = "127.0.0.1:0".parse().expect("loopback");
    let mut opts = buyofu::server::ServeOptions::new(db.clone(), addr);
    // The bench measures latency; the request time limit must not cut it short.
    opts.request_timeout = std::time::Duration::from_secs(300);
    let server = buyofu::server::bind(&opts)
        .expect("bind loopback")
        .spawn()
        .expect("serve");
    let status = http::get(server, "/api/status").json();
    let vocab = http::get(server, "/api/vocabulary").json();
    let queries: Vec<String> = vocab["pairs"]
        .as_array()
        .expect("a trained vocabulary")
        .iter()
        .take(16)
        .map(|p| {
            format!(
                "{} {}",
                p["pair"][0].as_str().unwrap_or(""),
                p["pair"][1].as_str().unwrap_or("")
            )
        })
        .collect();
    assert!(!queries.is_empty(), "no trained pairs");
    let requests = env_usize("BUYOFU_BENCH_REQUESTS", 96);
    let clients = env_usize("BUYOFU_BENCH_CLIENTS", CLIENTS).max(1);
    for q in queries.iter().take(4) {
        let r = http::get(server, &format!("/api/search?q={}", http::enc(q)));
        assert_eq!(r.status, 200, "{}", r.text());
    }
    let t0 = Instant::now();
    let handles: Vec<_> = (0..clients)
        .map(|c| {
            let queries = queries.clone();
            std::thread::spawn(move || {
                let mut lat = Vec::new();
                for i in (c..requests).step_by(clients) {
                    let q = &queries[i % queries.len()];
                    let t = Instant::now();
                    let r = http::get(server, &format!("/api/search?q={}&top=12", http::enc(q)));
                    lat.push(t.elapsed().as_secs_f64() * 1000.0);
                    assert_eq!(r.status, 200, "{}", r.text());
                }
                lat
            })
        })
        .collect();
    let mut lat: Vec<f64> = handles
        .into_iter()
        .flat_map(|h| h.join().expect("client"))
        .collect();
    let wall = t0.elapsed().as_secs_f64();
    lat.sort_by(|a, b| a.total_cmp(b));
    println!(
        "serve_load: database {} takes, {} motions; {} searches by {clients} clients in {wall:.2} s ({:.1}/s)",
        status["takes"],
        status["motions"],
        lat.len(),
        lat.len() as f64 / wall
    );
    println!(
        "serve_load: search round trip p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        percentile(&lat, 0.5),
        percentile(&lat, 0.99),
        lat.last().copied().unwrap_or(0.0)
    );

    // The frames of the motion closest to 5 s (at the take's own rate and at the page's 30 fps).
    let mut best: Option<(i64, i64, f64)> = None;
    for take in 1..=status["takes"].as_i64().unwrap_or(0).min(40) {
        let t = http::get(server, &format!("/api/takes/{take}/timeline")).json();
        let fps = t["take"]["fps"].as_f64().unwrap_or(30.0);
        for m in t["motions"].as_array().into_iter().flatten() {
            let n =
                m["end_frame"].as_i64().unwrap_or(0) - m["start_frame"].as_i64().unwrap_or(0) + 1;
            let secs = n as f64 / fps;
            if best.is_none_or(|b| (secs - 5.0).abs() < (b.2 - 5.0).abs()) {
                best = Some((m["motion"].as_i64().unwrap_or(0), n, secs));
            }
        }
    }
    if let Some((id, n, secs)) = best {
        for q in ["", "?fps=30"] {
            let path = format!("/api/motions/{id}/frames{q}");
            let plain = http::get(server, &path);
            let gz = http::get_with(server, &path, &["Accept-Encoding: gzip"]);
            println!(
                "serve_load: frames of motion {id} ({n} frames, {secs:.2} s){q}: {} bytes JSON, {} bytes on the wire with gzip",
                plain.body.len(),
                gz.wire_bytes
            );
        }
    }
}
