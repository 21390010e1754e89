//! The architecture of docs/architecture.md, enforced: a module uses only the modules
//! below it (`use crate::X` / `crate::X::` in its non-test code).

use std::collections::BTreeMap;
use std::path::Path;

/// Each library module and the modules it may use, space-separated (the
/// docs/architecture.md's layer table, bottom-up).
const ALLOWED: &[(&str, &str)] = &[
    ("linalg", ""),
    ("words", ""),
    ("subspace", "linalg"),
    ("skeleton", ""),
    ("formats", "skeleton"),
    ("standardise", "formats skeleton"),
    ("synth", "formats skeleton standardise"),
    ("features", "skeleton standardise"),
    ("segment", "features skeleton standardise"),
    ("index", "features linalg subspace words"),
    ("rank", "features index segment words subspace linalg"),
    ("store", "features index rank skeleton standardise words"),
    (
        "ingest",
        "features formats skeleton standardise store words",
    ),
    (
        "eval",
        "features index ingest rank segment skeleton standardise synth words subspace",
    ),
    (
        "engine",
        "features formats index ingest rank segment skeleton standardise store words subspace",
    ),
    (
        "server",
        "engine features formats index rank skeleton standardise store words",
    ),
];

/// The non-test part of a source file (everything before `#[cfg(test)]`).
fn code(text: &str) -> &str {
    match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    }
}

fn uses(dir: &Path, out: &mut BTreeMap<String, Vec<String>>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            uses(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            let body = code(&text);
            let mut rest = body;
            while let Some(i) = rest.find("crate::") {
                rest = &rest[i + 7..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                out.entry(name).or_default().push(p.display().to_string());
            }
        }
    }
}

#[test]
fn every_module_uses_only_the_modules_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let allowed: BTreeMap<&str, Vec<&str>> = ALLOWED
        .iter()
        .map(|&(m, deps)| (m, deps.split_whitespace().collect()))
        .collect();
    let mut bad = Vec::new();
    for (module, ok) in &allowed {
        let mut found = BTreeMap::new();
        uses(&src.join(module), &mut found);
        for (used, files) in found {
            if used != *module
                && allowed.contains_key(used.as_str())
                && !ok.contains(&used.as_str())
            {
                bad.push(format!("{module} -> {used} ({})", files[0]));
            }
        }
    }
    assert!(bad.is_empty(), "layering broken:\n{}", bad.join("\n"));
    // Every module folder is in the table.
    for e in std::fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() && name != "bin" {
            assert!(
                allowed.contains_key(name.as_str()),
                "`{name}` is not in the table"
            );
        }
    }
}

/// The command line's and the server's crates stay in the binary and the
/// server: the library (and the Python package built on it) uses no clap, and
/// only `server` uses axum, tokio and tower-http.
#[test]
fn clap_axum_tokio_and_the_environment_stay_in_the_binary_and_the_server() {
    fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut bad = Vec::new();
    for p in &all {
        let rel = p
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if rel.starts_with("bin/") {
            continue;
        }
        let text = std::fs::read_to_string(p).unwrap();
        let body = code(&text);
        // The environment is the binary's to read: the library and the Python
        // package get typed settings (`Isa::set_active`, `amx::set_enabled`...).
        if body.contains("env::var") {
            bad.push(format!("{rel} reads the environment"));
        }
        let mut crates = vec!["clap::"];
        if !rel.starts_with("server/") {
            crates.extend(["axum::", "tokio::", "tower_http::"]);
        }
        for c in crates {
            if body.contains(c) {
                bad.push(format!("{rel} uses {c}"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
