//! One regression test per input that once failed: each is named after what
//! must happen with that input and says what it guards against. Every test drives the real binary,
//! as a user would.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Output;

fn cli(db: &Path, args: &[&str]) -> Cli {
    Cli::new().db(db).args(args)
}

fn run(db: &Path, args: &[&str]) -> Run {
    cli(db, args).run()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// A temporary folder and its `data` folder holding one 30-frame take
/// (`take_000.bvh`).
fn folder_of_one_take() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_takes(&data, 1, 30);
    (dir, data)
}

/// Makes a FIFO at `path`; false where `mkfifo` is missing or fails.
fn mkfifo(path: &Path) -> bool {
    std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

/// Moves the WAL into the main file and empties it.
fn checkpoint(db: &Path) {
    let c = rusqlite::Connection::open(db).unwrap();
    c.execute_batch("PRAGMA wal_checkpoint(TRUNCATE)").unwrap();
}

/// A temporary folder holding [`trained_db`]'s database.
fn trained() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    (dir, db)
}

/// A trained database of four small takes (two labelled motions each) in `dir/t.db`.
fn trained_db(dir: &Path) -> PathBuf {
    let takes = write_takes(&dir.join("base"), 4, 40);
    let labels = dir.join("labels.tsv");
    let mut l = String::new();
    for (i, t) in takes.iter().enumerate() {
        let stem = t.file_stem().unwrap().to_str().unwrap();
        let name = ["walk left", "walk right", "raise left", "raise right"][i];
        l.push_str(&format!(
            "{stem}\t0\t19\twhole\t{name}\n{stem}\t20\t39\twhole\t{name}\n"
        ));
    }
    std::fs::write(&labels, l).unwrap();
    let db = dir.join("t.db");
    cli(
        &db,
        &[
            "import",
            "--json",
            "--collection",
            "base",
            "--labels",
            labels.to_str().unwrap(),
            dir.join("base").to_str().unwrap(),
        ],
    )
    .json();
    cli(&db, &["train"]).ok();
    db
}

/// A humanoid BVH with one value replaced (`line` 0-based among frame lines).
fn poisoned_bvh(frames: usize, frame_line: usize, value: &str) -> String {
    let text = humanoid_bvh(frames, 0.5);
    let motion = text.find("Frame Time").unwrap();
    let head_end = motion + text[motion..].find('\n').unwrap() + 1;
    let mut lines: Vec<String> = text[head_end..].lines().map(str::to_string).collect();
    let mut vals: Vec<String> = lines[frame_line].split(' ').map(str::to_string).collect();
    vals[1] = value.to_string();
    lines[frame_line] = vals.join(" ");
    format!("{}{}\n", &text[..head_end], lines.join("\n"))
}

/// A BVH with a finite but absurd value (1e300), which once stored would poison
/// every later import, train and segment: the reader refuses it with the file
/// and line, nothing is committed, and later imports work.
#[test]
fn absurd_values_are_refused_with_file_and_line_and_commit_nothing() {
    let (dir, db) = trained();
    let before = fingerprint(&db);
    let bad = dir.path().join("poison.bvh");
    std::fs::write(&bad, poisoned_bvh(30, 3, "1e300")).unwrap();
    let e = cli(&db, &["import", bad.to_str().unwrap()]).fails(1);
    assert!(e.contains("poison.bvh") && e.contains("magnitude"), "{e}");
    assert_eq!(fingerprint(&db), before);
    // Plausible to the reader (1e8 cm) but 1000 km from the origin.
    std::fs::write(&bad, poisoned_bvh(30, 3, "1e8")).unwrap();
    let err = cli(&db, &["import", bad.to_str().unwrap()]).fails(1);
    assert!(err.contains("poison.bvh"), "{err}");
    assert_eq!(fingerprint(&db), before);
    // Frame Time 1e-308.
    let text = humanoid_bvh(10, 0.0).replace("Frame Time: 0.0333333", "Frame Time: 1e-308");
    std::fs::write(&bad, text).unwrap();
    let err = cli(&db, &["import", bad.to_str().unwrap()]).fails(1);
    assert!(err.contains("positive frame time"), "{err}");
    assert_eq!(fingerprint(&db), before);
    // --amc-fps 1e308 is a usage error.
    cli(
        &db,
        &["import", "--amc-fps", "1e308", bad.to_str().unwrap()],
    )
    .fails(2);
    // A later good import, train and segment still work.
    let good = write_takes(&dir.path().join("more"), 1, 40);
    cli(&db, &["import", good[0].to_str().unwrap()]).ok();
    cli(&db, &["train"]).ok();
    cli(&db, &["segment"]).ok();
}

/// An ASF with `:units length 1e-308`, which makes a leg 10^306 m long: refused.
#[test]
fn absurd_asf_unit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fx = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/formats");
    let asf = std::fs::read_to_string(fx.join("tiny.asf"))
        .unwrap()
        .replace("length 0.45", "length 1e-308");
    let asf_path = dir.path().join("s.asf");
    std::fs::write(&asf_path, asf).unwrap();
    let amc = dir.path().join("t.amc");
    std::fs::copy(fx.join("tiny.amc"), &amc).unwrap();
    let db = dir.path().join("t.db");
    let err = cli(
        &db,
        &[
            "import",
            "--skeleton",
            asf_path.to_str().unwrap(),
            amc.to_str().unwrap(),
        ],
    )
    .fails(1);
    assert!(!err.contains("panicked"), "{err}");
}

/// An import killed between storing the takes and indexing them must not leave
/// takes listed but not searchable: takes and dictionary rows commit together,
/// a kill right before the commit leaves the database exactly as it was, and a
/// retry works.
#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn import_and_index_commit_together_or_not_at_all() {
    let (dir, db) = trained();
    let before = fingerprint(&db);
    let more = write_takes(&dir.path().join("more"), 2, 40);
    let folder = more[0].parent().unwrap().to_str().unwrap().to_string();
    let o = cli(&db, &["import", "--collection", "c", &folder])
        .env("BUYOFU_FAILPOINT", "before-commit=1")
        .run();
    assert!(!o.status.success(), "the failpoint should have killed it");
    assert_eq!(integrity(&db), "ok");
    assert_eq!(fingerprint(&db), before);
    cli(&db, &["import", "--collection", "c", &folder]).ok();
    let v = cli(&db, &["search", "walk left", "--in", "c", "--json"]).json();
    assert_eq!(v["hits"].as_array().unwrap().len(), 2, "{v}");
    // Segment: candidates and their dictionary rows, the same rule.
    let before = fingerprint(&db);
    let o = cli(&db, &["segment"])
        .env("BUYOFU_FAILPOINT", "before-commit=1")
        .run();
    assert!(!o.status.success());
    assert_eq!(fingerprint(&db), before);
    cli(&db, &["check"]).ok();
}

/// `--top 1000000000` (a 320 GB allocation if taken as asked) and
/// `--top 18446744073709551615` (an overflow): absurd values are usage errors
/// and the largest allowed one runs in memory proportional to the hits.
#[test]
fn huge_top_is_a_usage_error_and_the_largest_allowed_runs() {
    let (_dir, db) = trained();
    for top in ["1000000000", "18446744073709551615", "0", "-3"] {
        cli(&db, &["search", "walk", "--top", top])
            .note(format!("--top {top}"))
            .fails(2);
    }
    cli(&db, &["search", "walk", "--top", "100000", "--json"]).ok();
    // The library itself with an absurd k: no abort.
    let store = buyofu::store::Store::open(&db).unwrap();
    let opts = buyofu::engine::SearchOptions {
        top: usize::MAX,
        ..Default::default()
    };
    let out = buyofu::engine::search(&store, "walk left", &opts).unwrap();
    assert!(out.hits.len() <= 8);
}

/// `export 1 my.db` (the database as the target) and an export onto a take's
/// own source file: the database and sources are refused even with --force;
/// any other existing file needs --force.
#[test]
fn export_never_overwrites_the_database_or_a_source_file() {
    let (dir, db) = trained();
    let before = fingerprint(&db);
    let src = dir.path().join("base/take_000.bvh");
    let src_bytes = std::fs::read(&src).unwrap();
    for force in [false, true] {
        let mut args = vec!["export", "1", db.to_str().unwrap()];
        if force {
            args.push("--force");
        }
        let err = cli(&db, &args).fails(1);
        assert!(err.contains("database"), "{err}");
        let mut args = vec!["export", "1", src.to_str().unwrap()];
        if force {
            args.push("--force");
        }
        let err = cli(&db, &args).fails(1);
        assert!(err.contains("source file"), "{err}");
    }
    assert_eq!(fingerprint(&db), before);
    assert_eq!(std::fs::read(&src).unwrap(), src_bytes);
    let out = dir.path().join("clip.bvh");
    std::fs::write(&out, "keep me").unwrap();
    cli(&db, &["export", "1", out.to_str().unwrap()]).fails(1);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    cli(&db, &["export", "1", out.to_str().unwrap(), "--force"]).ok();
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .starts_with("HIERARCHY")
    );
}

/// Imports a folder with `--json`, failing the test if it takes over a minute
/// (a blocked or exponential walk); the import must succeed.
fn import_within_a_minute(db: &Path, folder: &Path) -> (String, serde_json::Value) {
    let o = cli(db, &["import", "--json"])
        .arg(folder)
        .run_with_deadline(60)
        .expect("the import must finish: no blocking on a FIFO, no endless walk");
    let err = o.stderr_text();
    (err, o.json())
}

/// A folder linking to itself (one file imported 41 times if followed blindly)
/// and two self-links (an exponential walk): links are followed once, each real
/// file is imported once.
#[test]
fn symlink_loops_import_each_real_file_once() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_takes(&data, 2, 30);
    std::os::unix::fs::symlink(&data, data.join("loop1")).unwrap();
    std::os::unix::fs::symlink(&data, data.join("loop2")).unwrap();
    std::os::unix::fs::symlink(data.join("take_000.bvh"), data.join("again.bvh")).unwrap();
    let db = dir.path().join("t.db");
    let (err, v) = import_within_a_minute(&db, &data);
    assert_eq!(v["takes_added"], 2, "{v}");
    assert!(err.contains("note:"), "{err}");
}

/// A FIFO named `x.bvh` (a read blocks forever) and a link to /dev/zero (a
/// read never ends): non-regular files are skipped with a note.
#[test]
fn fifos_and_devices_are_skipped_not_read() {
    let (dir, data) = folder_of_one_take();
    let fifo = data.join("x.bvh");
    let ok = mkfifo(&fifo);
    std::os::unix::fs::symlink("/dev/zero", data.join("zero.bvh")).unwrap();
    let db = dir.path().join("t.db");
    let (err, v) = import_within_a_minute(&db, &data);
    assert_eq!(v["takes_added"], 1);
    assert!(err.contains("zero.bvh"), "{err}");
    if ok {
        assert!(err.contains("x.bvh"), "{err}");
        // Named explicitly: refused at once, not opened.
        let err = cli(&db, &["import", fifo.to_str().unwrap()])
            .run_with_deadline(60)
            .expect("must not block")
            .fails(1);
        assert!(err.contains("not a regular file"), "{err}");
    }
}

/// A database locked by another process past the busy timeout: the message
/// says another buyofu process holds the database, not SQLite's raw
/// "database is locked".
#[test]
fn a_locked_database_says_another_process_holds_it() {
    let (dir, db) = trained();
    let conn = rusqlite::Connection::open(&db).unwrap();
    conn.execute_batch("BEGIN IMMEDIATE").unwrap();
    let more = write_takes(&dir.path().join("more"), 1, 30);
    let err = cli(&db, &["import", more[0].to_str().unwrap()])
        .env("BUYOFU_BUSY_TIMEOUT_MS", "200")
        .fails(1);
    assert!(err.contains("another buyofu process"), "{err}");
    conn.execute_batch("ROLLBACK").unwrap();
}

/// A foreign SQLite file: refused with every byte unchanged (not switched to
/// WAL, header bytes 18-19, before the refusal).
#[test]
fn a_foreign_sqlite_file_is_refused_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let foreign = dir.path().join("other.db");
    {
        let c = rusqlite::Connection::open(&foreign).unwrap();
        c.execute_batch("CREATE TABLE notes(x TEXT); INSERT INTO notes VALUES ('mine');")
            .unwrap();
    }
    let more = write_takes(&dir.path().join("in"), 1, 30);
    refused_untouched(&foreign, &more[0]);
    // Not SQLite at all: refused naming the file, bytes unchanged.
    let junk = dir.path().join("junk.db");
    let bytes: Vec<u8> = (0..8192u32).map(|i| (i * 7 % 251) as u8).collect();
    std::fs::write(&junk, &bytes).unwrap();
    for args in [vec!["import", more[0].to_str().unwrap()], vec!["list"]] {
        let err = cli(&junk, &args).note(format!("{args:?}")).fails(1);
        assert!(err.contains("junk.db"), "{err}");
        assert_eq!(std::fs::read(&junk).unwrap(), bytes, "{args:?}");
    }
}

/// A foreign SQLite file with application id 0 and a table of its own named
/// `meta`: refused with every byte unchanged (not switched to WAL, header
/// bytes 18-19 from 1 to 2, before the refusal).
#[test]
fn a_foreign_file_with_a_meta_table_is_refused_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let foreign = dir.path().join("meta.db");
    {
        let c = rusqlite::Connection::open(&foreign).unwrap();
        c.execute_batch("CREATE TABLE meta(k TEXT, v TEXT); INSERT INTO meta VALUES ('a', 'b');")
            .unwrap();
    }
    let more = write_takes(&dir.path().join("in"), 1, 30);
    refused_untouched(&foreign, &more[0]);
}

/// Every command refuses `foreign` as not a buyofu database, every byte kept.
fn refused_untouched(foreign: &Path, take: &Path) {
    let bytes = std::fs::read(foreign).unwrap();
    for args in [
        vec!["import", take.to_str().unwrap()],
        vec!["list"],
        vec!["train"],
        vec!["segment"],
        vec!["search", "walk"],
    ] {
        let err = cli(foreign, &args).note(format!("{args:?}")).fails(1);
        assert!(err.contains("not a buyofu database"), "{err}");
        assert_eq!(std::fs::read(foreign).unwrap(), bytes, "{args:?}");
    }
}

/// `buyofu list | head -0`: a closed output pipe is a quiet exit 0, not exit
/// 101 with a backtrace.
#[test]
fn a_closed_output_pipe_is_a_quiet_exit() {
    let (_dir, db) = trained();
    for args in [vec!["list"], vec!["search", "walk left", "--top", "100"]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        // `ok` also asserts that nothing panicked.
        cli(&db, &args)
            .stdout(writer)
            .note(format!("{args:?}"))
            .ok();
    }
}

/// Non-UTF-8 file names, which stored lossily would make `export
/// --from-source` fail later: refused at import, clearly.
#[test]
fn non_utf8_file_names_are_refused_at_import() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    let name = std::ffi::OsStr::from_bytes(b"caf\xe9.bvh");
    std::fs::write(data.join(name), humanoid_bvh(30, 0.0)).unwrap();
    let db = dir.path().join("t.db");
    let err = cli(&db, &["import", data.to_str().unwrap()]).fails(1);
    assert!(err.contains("UTF-8"), "{err}");
    assert!(!db.exists() || fingerprint(&db).contains("takes=0"));
}

/// Labels that match no take: listed, and the import fails unless
/// --allow-unmatched-labels (never dropped silently).
#[test]
fn labels_matching_no_take_fail_the_import() {
    let dir = tempfile::tempdir().unwrap();
    let takes = write_takes(&dir.path().join("in"), 1, 40);
    let labels = dir.path().join("l.tsv");
    std::fs::write(
        &labels,
        "take_000\t0\t19\twhole\twalk\ntake_0O0\t0\t19\twhole\twalk\n",
    )
    .unwrap();
    let db = dir.path().join("t.db");
    let args = [
        "import",
        "--labels",
        labels.to_str().unwrap(),
        takes[0].to_str().unwrap(),
    ];
    let err = cli(&db, &args).fails(1);
    assert!(err.contains("take_0O0") && err.contains("line 2"), "{err}");
    let mut allowed = args.to_vec();
    allowed.insert(1, "--allow-unmatched-labels");
    cli(&db, &allowed).ok();
}

/// A BVH starting with a UTF-8 byte-order mark: it imports.
#[test]
fn a_bvh_with_a_byte_order_mark_imports() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bom.bvh");
    let mut bytes = vec![0xEF, 0xBB, 0xBF];
    bytes.extend(humanoid_bvh(30, 0.0).into_bytes());
    std::fs::write(&p, bytes).unwrap();
    cli(&dir.path().join("t.db"), &["import", p.to_str().unwrap()]).ok();
}

/// A damaged database: SQLite's error is said once, not repeated
/// (`database disk image is malformed: database disk image is malformed`).
#[test]
fn a_damaged_database_error_is_said_once() {
    let (_dir, db) = trained();
    checkpoint(&db);
    let mut bytes = std::fs::read(&db).unwrap();
    let n = bytes.len();
    for b in &mut bytes[4096..n.min(4096 * 6)] {
        *b = 0x5A;
    }
    std::fs::write(&db, &bytes).unwrap();
    let e = cli(&db, &["search", "walk"]).fails(1);
    let first = e.lines().next().unwrap_or("");
    for piece in first.split(": ") {
        if piece.len() > 12 {
            assert_eq!(
                first.matches(piece).count(),
                1,
                "repeated `{piece}` in {first}"
            );
        }
    }
}

/// `--db missing.db search walk`: read commands on a missing database are an
/// error and create nothing.
#[test]
fn read_commands_never_create_a_database() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("missing.db");
    for args in [
        vec!["search", "walk"],
        vec!["list"],
        vec!["show", "1"],
        vec!["check"],
        vec!["train"],
        vec!["segment"],
    ] {
        cli(&db, &args).note(format!("{args:?}")).fails(1);
        assert!(!db.exists(), "{args:?} created the database");
    }
}

/// Read commands on a database: they open it read-only (a writable open fails
/// in a read-only folder), and the file is not modified.
#[test]
fn read_commands_leave_the_file_unmodified() {
    let (_dir, db) = trained();
    checkpoint(&db);
    let bytes = std::fs::read(&db).unwrap();
    for args in [
        vec!["list"],
        vec!["show", "1"],
        vec!["search", "walk left"],
        vec!["check"],
    ] {
        cli(&db, &args).note(format!("{args:?}")).ok();
    }
    assert_eq!(std::fs::read(&db).unwrap(), bytes);
}

/// Usage errors of every kind, range errors included: all exit 2.
#[test]
fn every_usage_error_exits_2() {
    let (dir, db) = trained();
    let f = dir.path().join("base/take_000.bvh");
    let f = f.to_str().unwrap();
    for args in [
        vec!["search", "walk", "--top", "0"],
        vec!["search", "walk", "--source", "x"],
        vec!["search", "walk", "--part", "tail"],
        vec!["search", "walk", "--suppress", "2"],
        vec!["search", "walk", "--duration-prior", "-1"],
        vec!["search", "walk", "--threshold", "p500"],
        vec!["train", "--kappa", "0"],
        vec!["train", "--kappa", "1.5"],
        vec!["train", "--points", "0"],
        vec!["train", "--landmarks", "1"],
        vec!["train", "--landmarks", "64", "--kernel", "linear"],
        vec!["train", "--landmarks", "64", "--preset", "paper"],
        vec!["import", "--units", "furlong", f],
        vec!["import", "--amc-fps", "0", f],
        vec!["remove"],
        vec!["segment", "--sigma", "nan"],
        vec!["segment", "--f-min", "0"],
        vec!["segment", "--f-min", "50", "--f-max", "20"],
        vec!["segment", "--t-min", "1e10"],
        vec!["demo", "--dir", "unused"],
        vec!["import", "--up", "sideways", f],
        // A clip's options without a clip, and an empty collection name.
        vec!["search", "walk", "--skeleton", "x.asf"],
        vec!["search", "walk", "--frames", "1..5"],
        vec!["import", "--collection", "", f],
    ] {
        cli(&db, &args).note(format!("{args:?}")).fails(2);
    }
}

/// `demo --help`: `demo` deletes and rewrites its own database under `--dir`,
/// so its help does not offer the global `--db`, which it refuses wherever
/// `--db` stands.
#[test]
fn demo_help_does_not_offer_the_db_it_refuses() {
    let help = bin().args(["demo", "--help"]).output().unwrap();
    assert_eq!(code(&help), 0);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(text.contains("--dir") && !text.contains("--db"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("mine.db").display().to_string();
    let unused = dir.path().join("unused").display().to_string();
    for args in [
        vec!["demo", "--db", &db, "--dir", &unused],
        vec!["--db", &db, "demo", "--dir", &unused],
    ] {
        let o = bin().args(&args).output().unwrap();
        assert_eq!(code(&o), 2, "{args:?}");
        assert!(stderr(&o).contains("drop --db"), "{}", stderr(&o));
    }
    assert!(!dir.path().join("unused").exists());
}

/// `--in nosuch`: an error naming the known collections, not 0 hits with exit 0.
#[test]
fn an_unknown_collection_is_an_error_naming_the_known_ones() {
    let (_dir, db) = trained();
    for args in [
        vec!["search", "walk", "--in", "bsae"],
        vec!["segment", "--in", "bsae"],
        vec!["train", "--from", "bsae"],
        vec!["list", "--collection", "bsae"],
        vec!["remove", "--collection", "bsae"],
    ] {
        let err = cli(&db, &args).note(format!("{args:?}")).fails(1);
        assert!(err.contains("base"), "{args:?}: {}", err);
    }
}

/// Errors under --json: JSON on stderr, not plain text.
#[test]
fn errors_under_json_are_json_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.bvh");
    std::fs::write(&bad, "HIERARCHY\nROOT a\n{\n OFFSET x 0 0\n").unwrap();
    let err = cli(
        &dir.path().join("t.db"),
        &["import", "--json", bad.to_str().unwrap()],
    )
    .fails(1);
    let v: serde_json::Value = serde_json::from_str(&err).unwrap();
    assert!(v["error"].as_str().unwrap().contains("bad.bvh"), "{v}");
    assert!(v["file"].as_str().unwrap().ends_with("bad.bvh"), "{v}");
    assert_eq!(v["line"], 4);
}

/// A usage error under `--json` (an unknown flag, a value out of range) was
/// clap's plain text: it is one JSON object on stderr, exit 2.
#[test]
fn usage_errors_under_json_are_json_on_stderr() {
    let (_dir, db) = trained();
    for args in [
        vec!["search", "walk", "--json", "--nosuch"],
        vec!["search", "walk", "--json", "--top", "0"],
    ] {
        let err = cli(&db, &args).note(format!("{args:?}")).fails(2);
        let v: serde_json::Value = serde_json::from_str(err.trim())
            .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {err}"));
        assert!(v["error"].as_str().is_some_and(|m| !m.is_empty()), "{v}");
        assert_eq!(v["usage"], true, "{v}");
    }
}

/// 100,000 labels on one take (20 s and 1.4 GB if import held per-motion
/// feature vectors): import holds none, so labels cost only their rows.
#[test]
fn many_labels_on_one_take_import() {
    let dir = tempfile::tempdir().unwrap();
    let takes = write_takes(&dir.path().join("in"), 1, 200);
    let labels = dir.path().join("l.tsv");
    let mut l = String::with_capacity(100_000 * 30);
    for i in 0..100_000 {
        let s = i % 180;
        l.push_str(&format!(
            "take_000\t{s}\t{}\twhole\twalk {}\n",
            s + 19,
            i % 7
        ));
    }
    std::fs::write(&labels, l).unwrap();
    let db = dir.path().join("t.db");
    let v = cli(
        &db,
        &[
            "import",
            "--json",
            "--labels",
            labels.to_str().unwrap(),
            takes[0].to_str().unwrap(),
        ],
    )
    .json();
    assert_eq!(v["basic_motions_added"], 100_000);
}

/// Recovery: `remove` deletes a take or a collection with its dictionary rows
/// in one transaction, and `check` finds a database whose dictionary lost rows.
#[test]
fn remove_and_check_keep_and_verify_a_whole_database() {
    let (dir, db) = trained();
    let more = write_takes(&dir.path().join("more"), 2, 40);
    cli(
        &db,
        &[
            "import",
            "--collection",
            "extra",
            more[0].parent().unwrap().to_str().unwrap(),
        ],
    )
    .ok();
    let v = cli(&db, &["remove", "--take", "1", "--json"]).json();
    assert_eq!(v["takes_removed"], 1);
    assert_eq!(v["motions_removed"], 2);
    cli(&db, &["remove", "--collection", "extra"]).ok();
    let v = cli(&db, &["check", "--json"]).json();
    assert_eq!(v["ok"], true);
    assert_eq!(v["takes"], 3);
    let v = cli(&db, &["search", "walk left", "--json"]).json();
    assert!(v["hits"].as_array().unwrap().iter().all(|h| h["take"] != 1));
    cli(&db, &["remove", "--take", "999"]).fails(1);
    // Damage: one part's dictionary loses its row map.
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute(
            "UPDATE dict_rows SET ids = x'' , rows = 0 WHERE part = 'legs'",
            [],
        )
        .unwrap();
    }
    let o = run(&db, &["check", "--json"]);
    assert_eq!(code(&o), 1, "{}", o.report());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["ok"], false);
    assert!(v["problems"][0].as_str().unwrap().contains("legs"), "{v}");
}

/// A database in a read-only folder, where SQLite cannot create the WAL side
/// files: `list` and `search` work, because read commands open the file
/// read-only, and immutable where no side file can exist. Run as `nobody`
/// (root ignores folder permissions); skipped with a reason where that is not
/// possible.
#[test]
fn read_commands_work_in_a_read_only_folder() {
    use std::os::unix::fs::PermissionsExt;
    let (dir, db) = trained();
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute_batch("PRAGMA wal_checkpoint(TRUNCATE); PRAGMA journal_mode=WAL;")
            .unwrap();
    }
    let share = dir.path().join("share");
    std::fs::create_dir(&share).unwrap();
    let ro = share.join("ro.db");
    std::fs::copy(&db, &ro).unwrap();
    let exe = dir.path().join("buyofu");
    std::fs::copy(env!("CARGO_BIN_EXE_buyofu"), &exe).unwrap();
    for (p, mode) in [
        (dir.path(), 0o755),
        (&exe, 0o755),
        (&ro, 0o644),
        (&share, 0o555),
    ] {
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
    }
    let probe = std::process::Command::new("runuser")
        .args(["-u", "nobody", "--"])
        .arg(&exe)
        .arg("--version")
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: cannot run as `nobody` here (runuser as root is needed)");
        return;
    }
    for args in [vec!["list"], vec!["search", "walk left"], vec!["check"]] {
        let o = std::process::Command::new("runuser")
            .args(["-u", "nobody", "--"])
            .arg(&exe)
            .arg("--db")
            .arg(&ro)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
    }
    let o = std::process::Command::new("runuser")
        .args(["-u", "nobody", "--"])
        .arg(&exe)
        .arg("--db")
        .arg(&ro)
        .args(["train"])
        .output()
        .unwrap();
    assert_eq!(
        code(&o),
        1,
        "a write in a read-only folder must fail cleanly"
    );
    std::fs::set_permissions(&share, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// Sensor takes imported after `train`: indexed in the import's own
/// transaction, so they are searchable (stored without dictionary rows they
/// would never be, and `check` would report it).
#[test]
fn sensor_takes_imported_after_training_are_indexed() {
    let (dir, db) = trained();
    let src = dir.path().join("base/take_001.bvh");
    let tsv = dir.path().join("s.tsv");
    Cli::new()
        .args(["sensors-sim", "--from"])
        .arg(&src)
        .arg("--out")
        .arg(&tsv)
        .ok();
    cli(
        &db,
        &[
            "import",
            "--format",
            "sensors",
            "--collection",
            "s",
            tsv.to_str().unwrap(),
        ],
    )
    .ok();
    cli(&db, &["check"]).ok();
    let v = cli(&db, &["search", "walk right", "--in", "s", "--json"]).json();
    assert_eq!(v["hits"].as_array().unwrap().len(), 1, "{v}");
}

/// A database without the `synonyms` table (which is created on a read-write
/// open only), opened read-only by `search`: it must still answer.
#[test]
fn read_only_search_of_a_database_without_newer_tables() {
    let (_dir, db) = trained();
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute_batch("DROP TABLE IF EXISTS synonyms").unwrap();
    }
    cli(&db, &["search", "walk left", "--json"]).ok();
}

/// `export --force` to a symbolic link or a FIFO (replaced, it would put a
/// regular file in its place; as root, `/dev/full` would become a BVH): refused,
/// untouched.
#[test]
fn export_force_never_replaces_a_link_or_a_special_file() {
    let (dir, db) = trained();
    let target = dir.path().join("kept.txt");
    std::fs::write(&target, "keep me").unwrap();
    let link = dir.path().join("link.bvh");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let err = cli(&db, &["export", "1", link.to_str().unwrap(), "--force"]).fails(1);
    assert!(err.contains("symbolic link"), "{err}");
    let kind = |p: &Path| std::fs::symlink_metadata(p).unwrap().file_type();
    assert!(kind(&link).is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    let fifo = dir.path().join("pipe.bvh");
    if mkfifo(&fifo) {
        let err = cli(&db, &["export", "1", fifo.to_str().unwrap(), "--force"]).fails(1);
        assert!(err.contains("not a regular file"), "{err}");
        use std::os::unix::fs::FileTypeExt;
        assert!(kind(&fifo).is_fifo());
    }
    let err = cli(&db, &["export", "1", "/dev/null", "--force"]).fails(1);
    assert!(err.contains("not a regular file"), "{err}");
}

/// `sensors-sim --out DB` and `eval --json DB`: the database (any SQLite file)
/// is refused with or without `--force`, before any work, and any other
/// existing file needs `--force`.
#[test]
fn sensors_sim_and_eval_json_never_replace_the_database() {
    let (dir, db) = trained();
    let before = fingerprint(&db);
    let take = dir.path().join("base/take_000.bvh");
    let sim = |out: &Path, force: bool| {
        let mut args = vec!["sensors-sim", "--from", take.to_str().unwrap(), "--out"];
        args.push(out.to_str().unwrap());
        if force {
            args.push("--force");
        }
        cli(&db, &args)
    };
    for force in [false, true] {
        let err = sim(&db, force).fails(1);
        assert!(err.contains("database"), "{err}");
        let mut args = vec![
            "eval",
            "--dataset",
            "hdm05",
            "--data",
            "/nonexistent",
            "--json",
        ];
        args.push(db.to_str().unwrap());
        if force {
            args.push("--force");
        }
        let err = cli(&db, &args).fails(1);
        assert!(err.contains("database"), "{err}");
    }
    assert_eq!(fingerprint(&db), before);
    // Another database, not the open one: refused as a SQLite file.
    let other = dir.path().join("other.db");
    std::fs::copy(&db, &other).unwrap();
    let err = sim(&other, true).fails(1);
    assert!(err.contains("SQLite"), "{err}");
    // An ordinary existing file: only with --force.
    let out = dir.path().join("s.tsv");
    std::fs::write(&out, "keep me").unwrap();
    let err = sim(&out, false).fails(1);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    sim(&out, true).ok();
    assert_ne!(std::fs::read_to_string(&out).unwrap(), "keep me");
}

/// `--labels`, `--body-map`, `--sensor-map` and `synonyms set` read
/// `/dev/zero` until out of memory, and a FIFO as `--labels` or `--db`
/// blocked forever: side inputs and the database must be regular files,
/// refused at once naming the file otherwise.
#[test]
fn side_inputs_and_db_given_as_dev_zero_or_a_fifo_are_refused_at_once() {
    let (dir, data) = folder_of_one_take();
    let take = data.join("take_000.bvh");
    let take = take.to_str().unwrap();
    let db = dir.path().join("t.db");
    let fifo = dir.path().join("pipe");
    let have_fifo = mkfifo(&fifo);
    let fifo = fifo.to_str().unwrap();
    let tsv = dir.path().join("s.tsv");
    std::fs::write(&tsv, "# buyofu sensors 1\n").unwrap();
    let tsv = tsv.to_str().unwrap();
    let mut cases: Vec<Vec<&str>> = vec![
        vec!["import", "--labels", "/dev/zero", take],
        vec!["import", "--body-map", "/dev/zero", take],
        vec![
            "import",
            "--format",
            "sensors",
            "--sensor-map",
            "/dev/zero",
            tsv,
        ],
    ];
    if have_fifo {
        cases.push(vec!["import", "--labels", fifo, take]);
    }
    for args in &cases {
        let err = cli(&db, args)
            .run_with_deadline(30)
            .unwrap_or_else(|| panic!("{args:?} blocked"))
            .fails(1);
        assert!(err.contains("not a regular file"), "{args:?}: {err}");
    }
    cli(&db, &["import", take]).ok();
    let err = cli(&db, &["synonyms", "set", "/dev/zero"])
        .run_with_deadline(30)
        .expect("synonyms set blocked")
        .fails(1);
    assert!(
        err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
    if have_fifo {
        for args in [vec!["list"], vec!["import", take]] {
            let err = Cli::new()
                .db(fifo)
                .args(&args)
                .run_with_deadline(30)
                .unwrap_or_else(|| panic!("--db FIFO {args:?} blocked"))
                .fails(1);
            assert!(err.contains("not a regular file"), "{args:?}: {err}");
        }
    }
}

/// A hard link is another name for the same file: it was imported twice.
#[test]
fn a_folder_with_a_hard_link_to_a_take_imports_it_once() {
    let (dir, data) = folder_of_one_take();
    std::fs::hard_link(data.join("take_000.bvh"), data.join("again.bvh")).unwrap();
    let db = dir.path().join("t.db");
    let (err, v) = import_within_a_minute(&db, &data);
    assert_eq!(v["takes_added"], 1, "{v}");
    let note = err.lines().find(|l| l.contains("again.bvh"));
    assert!(note.is_some_and(|l| l.contains("hard link")), "{err}");
}

/// Labels naming a take by a stem that two imported files share labelled
/// both silently: refused, naming both files and the label's line.
#[test]
fn a_label_stem_shared_by_two_files_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    write_takes(&dir.path().join("data/a"), 1, 30);
    write_takes(&dir.path().join("data/b"), 1, 30);
    let labels = dir.path().join("labels.tsv");
    std::fs::write(&labels, "take_000\t0\t9\twhole\twalk\n").unwrap();
    let db = dir.path().join("t.db");
    let data = dir.path().join("data");
    let err = cli(&db, &["import", "--labels"])
        .arg(&labels)
        .arg(&data)
        .fails(1);
    assert!(err.contains("labels.tsv:1"), "{err}");
    assert!(
        err.contains("a/take_000.bvh") && err.contains("b/take_000.bvh"),
        "{err}"
    );
    // Named by path, the label is one take's.
    let path = data.join("a/take_000.bvh");
    std::fs::write(&labels, format!("{}\t0\t9\twhole\twalk\n", path.display())).unwrap();
    cli(&db, &["import", "--labels"])
        .arg(&labels)
        .arg(&data)
        .ok();
}

/// Garbage after a BVH's declared frames was accepted as "rows ignored";
/// one or two extra rows (an exporter's rest pose) still are.
#[test]
fn a_bvh_with_garbage_after_its_frames_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.bvh");
    let mut src = humanoid_bvh(10, 0.0);
    for _ in 0..1000 {
        src.push_str("garbage that is no frame\n");
    }
    std::fs::write(&p, &src).unwrap();
    let db = dir.path().join("t.db");
    let err = cli(&db, &["import"]).arg(&p).fails(1);
    assert!(err.contains("g.bvh") && err.contains("`garbage`"), "{err}");
    assert!(err.contains("--lenient"), "{err}");
}

/// A large file that is no BVH was read whole before failing on its first
/// token: a sparse 1 GiB file is refused from its head, at once.
#[test]
fn a_1_gib_file_that_is_no_bvh_fails_on_its_first_token_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("big.bvh");
    let mut f = std::fs::File::create(&p).unwrap();
    std::io::Write::write_all(&mut f, b"GARBAGE\n").unwrap();
    f.set_len(1 << 30).unwrap();
    drop(f);
    let db = dir.path().join("t.db");
    let t0 = std::time::Instant::now();
    let err = cli(&db, &["import"])
        .arg(&p)
        .run_with_deadline(60)
        .expect("must not hang")
        .fails(1);
    let secs = t0.elapsed().as_secs_f64();
    assert!(
        err.contains("big.bvh: line 1, column 1: expected `HIERARCHY`"),
        "{err}"
    );
    assert!(secs < 5.0, "{secs:.2} s");
}
