//! Ctrl-C on a ring kind (Table 3, kind `alignments`, at CI scale): the running cases stop at
//! their next block, the finished ones are written where `--resume` reads them, the error
//! says exactly that, and a resumed run completes the table from them.
//!
//! The stop flag is process-wide: this file is its own test binary, and its one test sets
//! and clears the flag in order.

use repro::Scale;
use repro::runner::{self, RunOptions, RunRecord, Stopped};

mod common;
use common::root;

#[test]
fn ctrl_c_writes_the_finished_cases_and_resume_completes_the_table() {
    let file = root().join("experiments/table3.toml");
    let out = std::env::temp_dir().join(format!("sph-av-test-ctrl-c-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let labels: Vec<String> = ["α=0.0 None", "α=0.1 None", "α=0.5 None"]
        .map(String::from)
        .to_vec();
    let opts = RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        progress: false,
        cases: Some(labels.clone()),
        ..Default::default()
    };
    // The first case finishes (it lands in the run cache the next call shares); then Ctrl-C
    // comes before the others have run a block.
    let first = RunOptions {
        cases: Some(vec![labels[0].clone()]),
        out: Some(out.join("first")),
        ..opts.clone()
    };
    repro::alignments::repro(&file, &root(), &first).unwrap();
    runner::request_stop();
    let err = repro::alignments::repro(&file, &root(), &opts).expect_err("stopped");
    runner::clear_stop();
    let stopped = err.downcast_ref::<Stopped>().expect("a Stopped error");
    let msg = stopped.to_string();
    assert!(
        msg.contains(&format!("finished case(s) `{}`", labels[0])),
        "{msg}"
    );
    for l in &labels[1..] {
        assert!(msg.contains(&format!("`{l}` at t = 0 yr")), "{msg}");
    }
    assert!(msg.contains("--resume"), "{msg}");
    // What was written: the record of the finished case and its series; no table.
    let record: RunRecord =
        toml::from_str(&std::fs::read_to_string(out.join("run.toml")).unwrap()).unwrap();
    let written: Vec<&str> = record.case.iter().map(|c| c.label.as_str()).collect();
    assert_eq!(written, [labels[0].as_str()]);
    assert!(out.join("alignment_timeseries.parquet").exists());
    // ... and its full result, so that the stopped folder can be `--merge`d as a part.
    let cases: Vec<_> = std::fs::read_dir(out.join("cases")).unwrap().collect();
    assert_eq!(cases.len(), 1, "{cases:?}");
    assert!(!out.join("table3.md").exists(), "no table after a stop");

    // --resume reads the finished case back and runs the other two.
    let resumed = RunOptions {
        resume: true,
        ..opts.clone()
    };
    let md = repro::alignments::repro(&file, &root(), &resumed).unwrap();
    let record: RunRecord =
        toml::from_str(&std::fs::read_to_string(out.join("run.toml")).unwrap()).unwrap();
    assert_eq!(record.resumed_cases, [labels[0].clone()]);
    assert_eq!(record.case.len(), 3);
    // Table rows are `| α | pressure | switch | ... | wall (s) |`.
    for alpha in ["0.0", "0.1", "0.5"] {
        let row = format!("| {alpha} | no | None |");
        assert!(md.contains(&row), "{row} missing from the table:\n{md}");
    }
    // The read-back row equals the row of the run that finished it, but for its wall time.
    let first_md = std::fs::read_to_string(out.join("first/table3.md")).unwrap();
    let row = |text: &str| {
        let line = text
            .lines()
            .find(|l| l.starts_with("| 0.0 | no | None |"))?;
        let cells: Vec<&str> = line.split('|').collect();
        Some(cells[..cells.len() - 2].join("|"))
    };
    assert!(row(&md).is_some());
    assert_eq!(row(&md), row(&first_md));
    std::fs::remove_dir_all(&out).unwrap();
}
