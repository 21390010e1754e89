//! The hot query (docs/performance.md, "Hot query", with its target): a
//! loaded [`Searcher`] answering word queries from memory, with ZT-norm, the
//! fused legs part, the duration prior, suppression and filters, beside numpy's
//! naive weighted sum + top-10 over the same number of rows and as many
//! columns, measured in the same run.
//!
//! BUYOFU_BENCH_DB names the database (e.g. the one `benches/scale.sh`
//! builds: 10^4 labelled motions, about 10^6 candidates); without it a small
//! one is built (synth 4 x 6, import, train, segment). BUYOFU_BENCH_REPEAT
//! sets the searches per query and filter (default 20); BUYOFU_BENCH_FILTER runs
//! one filter only (`all sources`, `source auto`, `source manual`, `collection`);
//! BUYOFU_BENCH_QUERIES the number of most frequent pairs queried (default 8).
//!
//! Run: `cargo bench --bench hot_search` (numpy from `pip install numpy`; its
//! row is skipped, with a message, when python3 has no numpy).

mod common;

/// The allocator the `buyofu` binary (and so its server) runs with.
#[global_allocator]
static ALLOC: buyofu::huge_pages::HugePageAlloc = buyofu::huge_pages::HugePageAlloc;

use buyofu::engine::{SearchOptions, Searcher};
use buyofu::features::Part;
use buyofu::store::{MotionSource, OpenMode, Store};
use common::{env_usize, percentile};
use std::time::Instant;

/// numpy's naive weighted sum of `cols` f32 columns of `rows` rows and a
/// top-10, median milliseconds over `repeat` runs (None: no numpy).
fn numpy_ms(rows: usize, cols: usize, repeat: usize) -> Option<f64> {
    let script = format!(
        r#"
import time, numpy as np
rng = np.random.default_rng(7)
c = [rng.standard_normal({rows}, dtype=np.float32) for _ in range({cols})]
w = rng.random({cols}, dtype=np.float32)
t = []
for _ in range({repeat}):
    t0 = time.perf_counter()
    s = w[0] * c[0]
    for j in range(1, {cols}):
        s += w[j] * c[j]
    i = np.argpartition(-s, 10)[:10]
    i = i[np.argsort(-s[i])]
    t.append((time.perf_counter() - t0) * 1e3)
t.sort()
print(t[len(t) // 2])
"#
    );
    let o = std::process::Command::new("python3")
        .args(["-c", &script])
        .output()
        .ok()?;
    if !o.status.success() {
        eprintln!(
            "hot_search: numpy row skipped: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        );
        return None;
    }
    String::from_utf8_lossy(&o.stdout).trim().parse().ok()
}

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let Some(db) = common::bench_db("hot_search", env!("CARGO_BIN_EXE_buyofu"), dir.path()) else {
        return;
    };
    let store = Store::open_with(&db, OpenMode::ReadOnly).expect("open the database");
    let rss0 = rss_mb();
    let t0 = Instant::now();
    let s = Searcher::load(&store).expect("load");
    println!(
        "hot_search: loaded {} parts, {} whole-body rows in {:.0} ms (RSS +{:.0} MB)",
        s.parts().len(),
        s.rows(Part::Whole),
        t0.elapsed().as_secs_f64() * 1e3,
        rss_mb() - rss0
    );
    let vocab = buyofu::engine::vocabulary::vocabulary(&store, Part::Whole).expect("vocabulary");
    let queries: Vec<String> = vocab
        .pairs
        .iter()
        .take(env_usize("BUYOFU_BENCH_QUERIES", 8))
        .map(|p| format!("{} {}", p.pair[0], p.pair[1]))
        .collect();
    assert!(!queries.is_empty(), "no trained pairs");
    let collection = store
        .collections(None)
        .expect("collections")
        .first()
        .map(|c| c.name.clone())
        .unwrap_or_default();
    let repeat = env_usize("BUYOFU_BENCH_REPEAT", 20);
    let filters: [(&str, Option<MotionSource>, Vec<String>); 4] = [
        ("all sources", None, vec![]),
        ("source auto", Some(MotionSource::Auto), vec![]),
        ("source manual", Some(MotionSource::Manual), vec![]),
        ("collection", None, vec![collection]),
    ];
    let mut columns = 0usize;
    // BUYOFU_BENCH_FILTER: only the filter of that name (e.g. for a profile).
    let only = std::env::var("BUYOFU_BENCH_FILTER").ok();
    for (name, source, collections) in filters
        .iter()
        .filter(|f| only.as_deref().is_none_or(|o| o == f.0))
    {
        let opts = SearchOptions {
            top: 10,
            source: *source,
            collections: collections.clone(),
            ..Default::default()
        };
        let mut lat = Vec::new();
        for q in &queries {
            let out = s.search(q, &opts).expect("search");
            columns = columns.max(out.classes.len());
            for _ in 0..repeat {
                let t = Instant::now();
                let out = s.search(q, &opts).expect("search");
                lat.push(t.elapsed().as_secs_f64() * 1e3);
                std::hint::black_box(out);
            }
        }
        lat.sort_by(|a, b| a.total_cmp(b));
        println!(
            "hot_search: {name:<14} p50 {:.2} ms  p99 {:.2} ms  ({} searches)",
            percentile(&lat, 0.5),
            percentile(&lat, 0.99),
            lat.len()
        );
    }
    let rows = s.rows(Part::Whole);
    if let Some(np) = numpy_ms(rows, columns.max(1), repeat.max(5)) {
        println!(
            "hot_search: numpy weighted sum + top-10 over {rows} rows x {} columns: p50 {np:.2} ms",
            columns.max(1)
        );
    }
}

/// This process's resident memory in MB (Linux; 0 elsewhere).
fn rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}
