//! A mutation campaign over the readers and the import path: seeded mutations
//! of small fixture files (truncation, byte flips, line deletion and
//! duplication, absurd numbers, huge counts), each imported into a copy of a
//! trained database by the real binary under a memory limit and a deadline.
//! Every input must end in exit 0 (imported) or 1 (refused, naming the file),
//! never a panic, a signal, a hang or a blow-up; after every refusal the
//! database is exactly as it was. The outcome table is printed.

mod common;

use buyofu::synth::rng::Rng;
use common::*;
use std::collections::BTreeMap;

/// One base input: the file to mutate and how to import it.
struct Fixture {
    name: &'static str,
    /// File name of the mutated copy.
    file: &'static str,
    text: Vec<u8>,
    /// Extra files written beside the mutated one: (name, bytes).
    beside: Vec<(&'static str, Vec<u8>)>,
    /// Import arguments before the path; `{dir}` is replaced by the input folder.
    args: Vec<&'static str>,
    /// Which file the import reads as the motion file (relative to the folder).
    target: &'static str,
}

/// A VICON-named humanoid ASF (1 unit = 1/0.45 inch) and a 40-frame AMC, so
/// that the unmutated pair imports through the built-in `vicon` body map.
fn humanoid_asf_amc() -> (Vec<u8>, Vec<u8>) {
    // (name, parent, direction, length, dof)
    let bones: &[(&str, &str, [f64; 3], f64, &str)] = &[
        ("lhipjoint", "root", [1.0, -0.3, 0.0], 1.6, ""),
        ("lfemur", "lhipjoint", [0.0, -1.0, 0.0], 7.4, "rx ry rz"),
        ("ltibia", "lfemur", [0.0, -1.0, 0.0], 7.4, "rx"),
        ("lfoot", "ltibia", [0.0, -0.2, 1.0], 2.2, "rx rz"),
        ("ltoes", "lfoot", [0.0, 0.0, 1.0], 1.0, "rx"),
        ("rhipjoint", "root", [-1.0, -0.3, 0.0], 1.6, ""),
        ("rfemur", "rhipjoint", [0.0, -1.0, 0.0], 7.4, "rx ry rz"),
        ("rtibia", "rfemur", [0.0, -1.0, 0.0], 7.4, "rx"),
        ("rfoot", "rtibia", [0.0, -0.2, 1.0], 2.2, "rx rz"),
        ("rtoes", "rfoot", [0.0, 0.0, 1.0], 1.0, "rx"),
        ("lowerback", "root", [0.0, 1.0, 0.0], 2.0, "rx ry rz"),
        ("upperback", "lowerback", [0.0, 1.0, 0.0], 2.0, "rx ry rz"),
        ("thorax", "upperback", [0.0, 1.0, 0.0], 2.0, "rx ry rz"),
        ("lowerneck", "thorax", [0.0, 1.0, 0.0], 1.5, "rx ry rz"),
        ("upperneck", "lowerneck", [0.0, 1.0, 0.0], 1.5, "rx ry rz"),
        ("head", "upperneck", [0.0, 1.0, 0.0], 1.5, "rx ry rz"),
        ("lclavicle", "lowerneck", [1.0, 0.0, 0.0], 3.0, "ry rz"),
        ("lhumerus", "lclavicle", [0.0, -1.0, 0.0], 5.0, "rx ry rz"),
        ("lradius", "lhumerus", [0.0, -1.0, 0.0], 4.5, "rx"),
        ("lwrist", "lradius", [0.0, -1.0, 0.0], 0.5, "ry"),
        ("lhand", "lwrist", [0.0, -1.0, 0.0], 1.2, "rx rz"),
        ("rclavicle", "lowerneck", [-1.0, 0.0, 0.0], 3.0, "ry rz"),
        ("rhumerus", "rclavicle", [0.0, -1.0, 0.0], 5.0, "rx ry rz"),
        ("rradius", "rhumerus", [0.0, -1.0, 0.0], 4.5, "rx"),
        ("rwrist", "rradius", [0.0, -1.0, 0.0], 0.5, "ry"),
        ("rhand", "rwrist", [0.0, -1.0, 0.0], 1.2, "rx rz"),
    ];
    let mut asf = String::from(
        "# humanoid\n:version 1.10\n:name VICON\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n:documentation\n  made by the mutation campaign\n:root\n   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n:bonedata\n",
    );
    for (i, (name, _, d, len, dof)) in bones.iter().enumerate() {
        asf.push_str(&format!(
            "  begin\n     id {}\n     name {name}\n     direction {} {} {}\n     length {len}\n     axis 0 0 0  XYZ\n",
            i + 1,
            d[0],
            d[1],
            d[2]
        ));
        if !dof.is_empty() {
            asf.push_str(&format!("    dof {dof}\n"));
        }
        asf.push_str("  end\n");
    }
    asf.push_str(":hierarchy\n  begin\n");
    let mut parents: Vec<&str> = vec!["root"];
    for b in bones {
        if !parents.contains(&b.1) {
            parents.push(b.1);
        }
    }
    for p in parents {
        let kids: Vec<&str> = bones.iter().filter(|b| b.1 == p).map(|b| b.0).collect();
        if !kids.is_empty() {
            asf.push_str(&format!("    {p} {}\n", kids.join(" ")));
        }
    }
    asf.push_str("  end\n");
    let mut amc = String::from("#!OML:ASF s.asf\n:FULLY-SPECIFIED\n:DEGREES\n");
    for f in 0..40 {
        let t = f as f64 / 120.0 * 4.0;
        amc.push_str(&format!(
            "{}\nroot {:.3} 17.0 {:.3} 0 {:.3} 0\n",
            f + 1,
            2.0 * t,
            t,
            10.0 * t
        ));
        for (name, _, _, _, dof) in bones {
            if dof.is_empty() {
                continue;
            }
            let n = dof.split(' ').count();
            let v: Vec<String> = (0..n)
                .map(|k| format!("{:.3}", 20.0 * (t + k as f64).sin()))
                .collect();
            amc.push_str(&format!("{name} {}\n", v.join(" ")));
        }
    }
    (asf.into_bytes(), amc.into_bytes())
}

fn fixtures() -> Vec<Fixture> {
    let (asf, amc) = humanoid_asf_amc();
    let labels = "take\tstart_frame\tend_frame\tpart\tname\nm\t0\t19\twhole\twalk left\nm\t20\t39\twhole\traise right\n";
    vec![
        Fixture {
            name: "humanoid bvh",
            file: "m.bvh",
            text: humanoid_bvh(40, 0.3).into_bytes(),
            beside: vec![],
            args: vec![],
            target: "m.bvh",
        },
        Fixture {
            name: "crlf bvh",
            file: "m.bvh",
            text: humanoid_bvh(40, 0.8)
                .replace(' ', "\t")
                .replace('\n', "\r\n")
                .into_bytes(),
            beside: vec![],
            args: vec![],
            target: "m.bvh",
        },
        Fixture {
            name: "amc",
            file: "m.amc",
            text: amc.clone(),
            beside: vec![("s.asf", asf.clone())],
            args: vec!["--skeleton", "{dir}/s.asf"],
            target: "m.amc",
        },
        Fixture {
            name: "asf",
            file: "s.asf",
            text: asf,
            beside: vec![("m.amc", amc)],
            args: vec!["--skeleton", "{dir}/s.asf"],
            target: "m.amc",
        },
        Fixture {
            name: "labels",
            file: "l.tsv",
            text: labels.as_bytes().to_vec(),
            beside: vec![("m.bvh", humanoid_bvh(40, 0.3).into_bytes())],
            args: vec!["--labels", "{dir}/l.tsv"],
            target: "m.bvh",
        },
    ]
}

const KINDS: [&str; 6] = [
    "truncate",
    "flip bytes",
    "delete line",
    "duplicate line",
    "absurd number",
    "huge count",
];

const ABSURD: [&str; 10] = [
    "1e300",
    "-1e308",
    "1e-308",
    "nan",
    "inf",
    "-inf",
    "99999999999",
    "1e9",
    "-0",
    "4e38",
];

fn lines(b: &[u8]) -> Vec<Vec<u8>> {
    b.split_inclusive(|&c| c == b'\n')
        .map(|l| l.to_vec())
        .collect()
}

/// Byte ranges of the numeric tokens of `b`.
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let starts = c.is_ascii_digit()
            || ((c == b'-' || c == b'.') && b.get(i + 1).is_some_and(|d| d.is_ascii_digit()));
        if starts && (i == 0 || b[i - 1].is_ascii_whitespace()) {
            let s = i;
            while i < b.len() && !b[i].is_ascii_whitespace() {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(text: &[u8], kind: usize, rng: &mut Rng) -> Vec<u8> {
    let n = text.len().max(1);
    match kind {
        0 => text[..rng.index(n)].to_vec(),
        1 => {
            let mut t = text.to_vec();
            for _ in 0..1 + rng.index(8) {
                let i = rng.index(n.min(t.len().max(1)));
                if let Some(b) = t.get_mut(i) {
                    *b ^= 1 << rng.index(8);
                }
            }
            t
        }
        2 | 3 => {
            let mut ls = lines(text);
            if ls.is_empty() {
                return text.to_vec();
            }
            let i = rng.index(ls.len());
            if kind == 2 {
                ls.remove(i);
            } else {
                let l = ls[i].clone();
                for _ in 0..1 + rng.index(3) {
                    ls.insert(i, l.clone());
                }
            }
            ls.concat()
        }
        4 | 5 => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_vec();
            }
            let (s, e) = nums[rng.index(nums.len())];
            let with: String = if kind == 4 {
                ABSURD[rng.index(ABSURD.len())].to_string()
            } else {
                [
                    "999999999999",
                    "4294967296",
                    "18446744073709551615",
                    "100000000",
                ][rng.index(4)]
                .to_string()
            };
            let mut t = text[..s].to_vec();
            t.extend_from_slice(with.as_bytes());
            t.extend_from_slice(&text[e..]);
            t
        }
        _ => unreachable!(),
    }
}

#[test]
fn mutation_campaign_exits_cleanly_and_never_changes_the_database_on_failure() {
    let dir = tempfile::tempdir().unwrap();
    // A trained base database, checkpointed into one file.
    let base = trained_db_named(
        dir.path(),
        "base",
        &["walk left", "raise right", "walk right"],
        40,
    );
    {
        let c = rusqlite::Connection::open(&base).unwrap();
        c.execute_batch("PRAGMA wal_checkpoint(TRUNCATE)").unwrap();
    }
    let base_print = fingerprint(&base);

    let fixtures = fixtures();
    let per = 18; // inputs per (fixture, kind): 5 x 6 x 18 = 540
    let mut jobs = Vec::new();
    for (fi, _) in fixtures.iter().enumerate() {
        for k in 0..KINDS.len() {
            for r in 0..per {
                jobs.push((fi, k, r));
            }
        }
    }
    let results: std::sync::Mutex<Vec<(usize, usize, &'static str)>> = Default::default();
    let failures: std::sync::Mutex<Vec<String>> = Default::default();
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for w in 0..2 {
            let (jobs, fixtures, results, failures, next, base, base_print) = (
                &jobs,
                &fixtures,
                &results,
                &failures,
                &next,
                &base,
                &base_print,
            );
            let root = dir.path().join(format!("w{w}"));
            s.spawn(move || {
                loop {
                    let j = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(fi, k, r)) = jobs.get(j) else {
                        break;
                    };
                    let f = &fixtures[fi];
                    let mut rng = Rng::derive(20261215, &[fi as u64, k as u64, r as u64]);
                    let input = root.join(format!("in{j}"));
                    std::fs::create_dir_all(&input).unwrap();
                    for (name, bytes) in &f.beside {
                        std::fs::write(input.join(name), bytes).unwrap();
                    }
                    std::fs::write(input.join(f.file), mutate(&f.text, k, &mut rng)).unwrap();
                    let db = root.join("work.db");
                    for suffix in ["-wal", "-shm"] {
                        let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
                    }
                    std::fs::copy(base, &db).unwrap();
                    let dir_s = input.display().to_string();
                    let mut cmd = std::process::Command::new("sh");
                    cmd.arg("-c")
                        .arg("ulimit -v 3000000; exec \"$@\"")
                        .arg("sh")
                        .arg(env!("CARGO_BIN_EXE_buyofu"))
                        .arg("--db")
                        .arg(&db)
                        .arg("import");
                    for a in &f.args {
                        cmd.arg(a.replace("{dir}", &dir_s));
                    }
                    cmd.arg(input.join(f.target));
                    let what = format!("{} / {} / #{r}", f.name, KINDS[k]);
                    let outcome = match run_with_deadline(&mut cmd, 60) {
                        None => {
                            failures
                                .lock()
                                .unwrap()
                                .push(format!("{what}: hung past 60 s"));
                            "hung"
                        }
                        Some(o) => {
                            let err = String::from_utf8_lossy(&o.stderr).into_owned();
                            match o.status.code() {
                                Some(0) => {
                                    let ok = integrity(&db);
                                    if ok != "ok" {
                                        failures
                                            .lock()
                                            .unwrap()
                                            .push(format!("{what}: integrity {ok}"));
                                    }
                                    "imported"
                                }
                                Some(1) => {
                                    if !err.contains(&dir_s) {
                                        failures.lock().unwrap().push(format!(
                                            "{what}: refusal names no input file: {err}"
                                        ));
                                    }
                                    if err.contains("panicked") {
                                        failures.lock().unwrap().push(format!("{what}: {err}"));
                                    }
                                    if &fingerprint(&db) != base_print {
                                        failures.lock().unwrap().push(format!(
                                            "{what}: the database changed after a refusal"
                                        ));
                                    }
                                    "refused"
                                }
                                other => {
                                    failures
                                        .lock()
                                        .unwrap()
                                        .push(format!("{what}: exit {other:?}: {err}"));
                                    "crashed"
                                }
                            }
                        }
                    };
                    results.lock().unwrap().push((fi, k, outcome));
                    let _ = std::fs::remove_dir_all(&input);
                }
            });
        }
    });
    let results = results.into_inner().unwrap();
    let mut table: BTreeMap<(usize, usize), (usize, usize, usize)> = BTreeMap::new();
    for (fi, k, o) in &results {
        let e = table.entry((*fi, *k)).or_default();
        match *o {
            "imported" => e.0 += 1,
            "refused" => e.1 += 1,
            _ => e.2 += 1,
        }
    }
    println!("mutation campaign: {} inputs", results.len());
    println!("| fixture | mutation | imported (exit 0) | refused (exit 1) | other |");
    println!("|---|---|---|---|---|");
    for ((fi, k), (a, b, c)) in &table {
        println!(
            "| {} | {} | {a} | {b} | {c} |",
            fixtures[*fi].name, KINDS[*k]
        );
    }
    let imported = results.iter().filter(|r| r.2 == "imported").count();
    let refused = results.iter().filter(|r| r.2 == "refused").count();
    println!(
        "total: {imported} imported, {refused} refused, {} other",
        results.len() - imported - refused
    );
    assert!(results.len() >= 500);
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
