//! The layers of `repro` (ARCHITECTURE.md): the shared modules import no experiment kind
//! (nor `kinds`, the registry above them all), and a kind imports another only where it builds on it through its public API (Table 3's
//! `alignments` runs `ring_spreading`'s cases; the `resolution` study reads `planet_disc`'s
//! folders). Read from the source: a `crate::<module>` path or a `use crate::<module>` names
//! what a file imports.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

mod common;

const SHARED: &[&str] = &[
    "config", "validate", "runner", "report", "plots", "snapshot", "ensemble", "merge", "rng",
    "ic", "paper", "readers",
];
const KINDS: &[&str] = &[
    "alignments",
    "cross_code",
    "keplerian_ring",
    "periodicity",
    "planet_disc",
    "resolution",
    "ring_calibration",
    "ring_spreading",
    "switch_values",
];
const ALLOWED: &[(&str, &str)] = &[
    ("alignments", "ring_spreading"),
    ("resolution", "planet_disc"),
];

fn src() -> PathBuf {
    common::root().join("crates/repro/src")
}

/// The Rust files of module `name`: `name.rs`, or every file under `name/`.
fn files_of(name: &str) -> Vec<PathBuf> {
    let file = src().join(format!("{name}.rs"));
    if file.is_file() {
        return vec![file];
    }
    let mut out = Vec::new();
    let mut stack = vec![src().join(name)];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap_or_else(|_| panic!("{}", dir.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    assert!(!out.is_empty(), "no module `{name}`");
    out
}

/// The top-level modules a file names as `crate::<module>`.
fn imports(file: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut found = BTreeSet::new();
    for (k, _) in text.match_indices("crate::") {
        // `repro::` paths in doc examples and `sph_core::...crate::` do not occur; a path
        // inside a comment counts too, which keeps the docs honest.
        let rest = &text[k + "crate::".len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            found.insert(name);
        }
    }
    found
}

#[test]
fn the_shared_layer_imports_no_kind() {
    for module in SHARED {
        for file in files_of(module) {
            let kinds: Vec<String> = imports(&file)
                .into_iter()
                .filter(|m| KINDS.contains(&m.as_str()) || m == "kinds")
                .collect();
            assert!(
                kinds.is_empty(),
                "{} imports the kinds {kinds:?}",
                file.display()
            );
        }
    }
}

#[test]
fn a_kind_imports_another_only_where_it_builds_on_it() {
    for kind in KINDS {
        for file in files_of(kind) {
            for other in imports(&file) {
                assert_ne!(
                    other,
                    "kinds",
                    "{}: a kind imports the registry above it",
                    file.display()
                );
                if other != *kind && KINDS.contains(&other.as_str()) {
                    assert!(
                        ALLOWED.contains(&(kind, other.as_str())),
                        "{} imports the kind `{other}`",
                        file.display()
                    );
                }
            }
        }
    }
    // The checks see something: the one kind that runs another's cases does import it.
    assert!(
        files_of("alignments")
            .iter()
            .any(|f| imports(f).contains("ring_spreading"))
    );
}
