//! The command line as a user meets it: bad input is one clear line naming file and key,
//! whatever RUST_BACKTRACE says; nothing runs before the input and the output folder are
//! known to be good.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("xtask runs")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn check_accepts_every_committed_file() {
    let o = xtask(&["check"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let files = std::fs::read_dir(root().join("experiments"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(out.lines().filter(|l| l.starts_with("ok ")).count(), files);
}

#[test]
fn a_bad_value_is_one_line_with_file_and_key_and_no_backtrace() {
    let dir = std::env::temp_dir().join(format!("sph-av-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("fig5_bad.toml");
    let text = std::fs::read_to_string(root().join("experiments/fig5.toml")).unwrap();
    let mutated = text.replace("map_extent = 16.0", "map_extent = -1.0");
    assert_ne!(text, mutated);
    std::fs::write(&bad, mutated).unwrap();
    for args in [
        vec!["check", bad.to_str().unwrap()],
        vec!["repro", bad.to_str().unwrap(), "--scale", "ci"],
    ] {
        let o = xtask(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with(&format!(
                "error: {}: `output.map_extent` = -1",
                bad.display()
            )),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_output_folder_is_refused_before_anything_runs() {
    let o = xtask(&[
        "repro",
        "table2",
        "--scale",
        "ci",
        "--out",
        "/dev/null/table2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("output folder /dev/null/table2: cannot create it"),
        "{err}"
    );
    assert!(!err.contains("backtrace"), "{err}");
}

#[test]
fn thread_counts_outside_1_to_1024_are_refused() {
    for n in ["0", "100000"] {
        let o = xtask(&["repro", "table2", "--scale", "ci", "--threads", n]);
        assert_eq!(o.status.code(), Some(2), "--threads {n}");
        assert!(stderr(&o).contains("--threads"), "{}", stderr(&o));
    }
}
