//! Ensembles (`seeds`): every case from several initial states, realisation 1 being the
//! file's own seed; the tables show mean ± standard error and judge the paper's orderings;
//! `--resume`, `--merge` and `--case` treat a realisation like a case. An insta snapshot pins
//! a 2-realisation CI-scale Table 2.

use polars::prelude::{DataFrame, ParquetReader, SerReader};
use repro::Scale;
use repro::report::significant;
use repro::runner::RunOptions;
use std::path::{Path, PathBuf};

mod common;
use common::{root, scratch};

fn opts(out: &Path, seeds: Option<usize>, cases: &[&str], merge: &[PathBuf]) -> RunOptions {
    RunOptions {
        scale: Scale::Ci,
        seeds,
        out: Some(out.to_owned()),
        progress: false,
        cases: Some(cases.iter().map(|s| s.to_string()).collect()),
        merge_from: merge.to_vec(),
        ..Default::default()
    }
}

fn parquet(path: &Path) -> DataFrame {
    ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap()
}

#[test]
fn table2_ensemble_of_two_realisations() {
    let file = root().join("experiments/table2.toml");
    let dir = scratch("table2");
    let cases = ["α=0.0 None", "α=1.0 None", "α=1.0 B", "α=1.0 NK"];
    let ens = dir.join("ensemble");
    let outcome =
        repro::ring_spreading::repro_ring(&file, &root(), &opts(&ens, Some(2), &cases, &[]))
            .unwrap();
    let r = &outcome.results;
    assert_eq!(r.len(), 8);
    let labels: Vec<&str> = r.iter().map(|c| c.label.as_str()).collect();
    assert_eq!(&labels[..2], &["α=0.0 None #1", "α=0.0 None #2"]);
    // Realisation 1 is the file's seed; 2 another; every case of realisation k shares it.
    let seed = 20100415;
    for pair in r.chunks(2) {
        assert_eq!((pair[0].seed, pair[0].realisation), (seed, 0));
        assert_eq!(pair[1].seed, repro::rng::realisation_seed(seed, 1));
        assert_ne!(pair[1].seed, seed);
        assert_ne!(pair[0].sigma_max, pair[1].sigma_max, "{}", pair[0].label);
    }
    common::assert_snapshots(&ens.join("snapshots"), 8, 4000..=4000);
    assert!(ens.join("snapshots/__1_0_B_.2.parquet").exists());

    // Realisation 1 is bit for bit the single run of the file's seed.
    let single = dir.join("single");
    let one =
        repro::ring_spreading::repro_ring(&file, &root(), &opts(&single, None, &["α=1.0 B"], &[]))
            .unwrap();
    let b1 = r.iter().find(|c| c.label == "α=1.0 B #1").unwrap();
    assert_eq!(one.results[0].sigma_max, b1.sigma_max);
    assert_eq!(one.results[0].label, "α=1.0 B");

    // The tables: one row per realisation, the markdown one per case with mean ± s.e.
    let frame = parquet(&ens.join("table2.parquet"));
    assert_eq!(frame.height(), 8);
    let md = &outcome.markdown;
    assert!(md.contains("scale `ci`, 2 realisations"), "{md}");
    let b_row = md
        .lines()
        .find(|l| l.starts_with("| 1.0 | B | no |"))
        .unwrap();
    let mean = 0.5 * (r[4].delta_sigma + r[5].delta_sigma);
    assert!(b_row.contains(&format!("| {mean:.2} ± ")), "{b_row}");
    // The orderings among these rows, and only those.
    assert!(md.contains("| B lowers δΣ at α = 1 (Table 2) | None α=1.0 > B α=1.0 |"));
    assert!(md.contains("NK lowest: below B"));
    assert!(!md.contains("TDV above B"), "{md}");
    // K and α_SS: K = α c h̄/ν_eff, α_SS = ν_eff Ω/c², checked against each other: their
    // product is α h̄ Ω / c, which involves no measured viscosity.
    let c =
        sph_core::units::isothermal_sound_speed(10.0, 2.35) / sph_core::units::code_to_years(1.0);
    let omega = 2.0 * std::f64::consts::PI / 10f64.powf(1.5);
    for x in r.iter().filter(|x| x.alpha > 0.0) {
        let h_bar =
            x.mean_smoothing_length.iter().sum::<f64>() / x.mean_smoothing_length.len() as f64;
        let product = x.viscosity_constant * x.alpha_ss;
        let expected = x.alpha * h_bar * omega / c;
        assert!(
            (product / expected - 1.0).abs() < 2e-3,
            "{}: K α_SS = {product}, α h̄ Ω / c = {expected}",
            x.label
        );
    }

    // `--case LABEL #k` picks one realisation; parts merged equal the ensemble's rows.
    let (p1, p2) = (dir.join("p1"), dir.join("p2"));
    repro::ring_spreading::repro_ring(&file, &root(), &opts(&p1, Some(2), &["α=1.0 B #1"], &[]))
        .unwrap();
    repro::ring_spreading::repro_ring(&file, &root(), &opts(&p2, Some(2), &["α=1.0 B #2"], &[]))
        .unwrap();
    let merged = dir.join("merged");
    let m = repro::ring_spreading::repro_ring(
        &file,
        &root(),
        &opts(&merged, Some(2), &["α=1.0 B"], &[p1, p2]),
    )
    .unwrap();
    assert_eq!(m.results.len(), 2);
    for (a, b) in m.results.iter().zip(&r[4..6]) {
        assert_eq!(
            (&a.label, &a.sigma_max, a.seed),
            (&b.label, &b.sigma_max, b.seed)
        );
    }

    // Snapshot of our numbers, 4 significant digits.
    let mut snap = String::from("case,realisation,seed,delta_sigma_pct,nu_eff,K,alpha_ss\n");
    for x in r {
        snap.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            x.case_label,
            x.realisation + 1,
            x.seed,
            significant(x.delta_sigma, 4),
            significant(x.effective_viscosity, 4),
            significant(x.viscosity_constant, 4),
            significant(x.alpha_ss, 4),
        ));
    }
    insta::assert_snapshot!("table2_two_realisations_ci", snap);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn table3_ensemble_resumes_and_reports_both_baselines() {
    let file = root().join("experiments/table3.toml");
    let dir = scratch("table3");
    let cases = ["α=0.0 None", "α=1.0 None"];
    let md = repro::alignments::repro(&file, &root(), &opts(&dir, Some(2), &cases, &[])).unwrap();
    assert!(md.contains("2 realisations"), "{md}");
    assert!(
        md.contains("| exact count: 2h encloses 50 neighbours |"),
        "{md}"
    );
    let frame = parquet(&dir.join("table3.parquet"));
    assert_eq!(frame.height(), 4);
    for name in ["initial_prograde_pct", "initial_prograde_pct_exact_count_h"] {
        let col = frame.column(name).unwrap().f64().unwrap().clone();
        let v: Vec<f64> = col.into_no_null_iter().collect();
        // Percentages; the two realisations of a case start from different rings, and both
        // cases of one realisation from the same ring.
        assert!(v.iter().all(|p| (0.0..=100.0).contains(p)), "{name}: {v:?}");
        assert_ne!(v[0], v[1], "{name}");
        assert_eq!((v[0], v[1]), (v[2], v[3]), "{name}");
    }
    // Everything read back: the same table, the exact-count baseline included.
    let mut again = opts(&dir, Some(2), &cases, &[]);
    again.resume = true;
    let resumed = repro::alignments::repro(&file, &root(), &again).unwrap();
    assert_eq!(resumed, md);
    let record: repro::runner::RunRecord =
        toml::from_str(&std::fs::read_to_string(dir.join("run.toml")).unwrap()).unwrap();
    assert_eq!(record.seeds, 2);
    assert_eq!(record.resumed_cases.len(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn seeds_out_of_range_or_for_a_one_realisation_kind_are_refused() {
    let text = std::fs::read_to_string(root().join("experiments/table2.toml")).unwrap();
    let file = Path::new("experiments/table2.toml");
    let zero = text.replace("seed = 20100415", "seed = 20100415\nseeds = 0");
    let e = repro::kinds::check_text(&zero, file)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("experiment.seeds") && e.contains("[1, 1000]"),
        "{e}"
    );
    let five = text.replace("seed = 20100415", "seed = 20100415\nseeds = 5");
    assert_eq!(repro::kinds::check_text(&five, file).unwrap().seeds, 5);
    let hash = text.replace("label = \"α=1.0 B\"", "label = \"α=1.0 B#2\"");
    let e = repro::kinds::check_text(&hash, file)
        .unwrap_err()
        .to_string();
    assert!(e.contains("case[4].label") && e.contains("no `#`"), "{e}");

    let fig2 = std::fs::read_to_string(root().join("experiments/fig2.toml")).unwrap();
    let seeded = fig2.replacen("\nseed = ", "\nseeds = 3\nseed = ", 1);
    let e = repro::kinds::check_text(&seeded, Path::new("experiments/fig2.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("experiment.seeds") && e.contains("runs one realisation"),
        "{e}"
    );
}

/// table2_ensemble.toml and table3_ensemble.toml are table2.toml and table3.toml with fewer
/// particles, five realisations and the paper's switches only (their cases are some of the
/// paper-scale file's, unchanged): a parameter changed in one file and not the other would
/// make the ensemble another experiment.
#[test]
fn the_ensemble_files_differ_from_tables_2_and_3_only_in_particles_seeds_and_name() {
    let read = |name: &str| -> toml::Table {
        let text = std::fs::read_to_string(root().join("experiments").join(name)).unwrap();
        toml::from_str(&text).unwrap()
    };
    let strip = |mut t: toml::Table| {
        t["ring"].as_table_mut().unwrap().remove("particles");
        t.remove("case");
        let e = t["experiment"].as_table_mut().unwrap();
        for key in ["name", "description", "seeds"] {
            e.remove(key);
        }
        t
    };
    for (paper, ensemble) in [
        ("table2.toml", "table2_ensemble.toml"),
        ("table3.toml", "table3_ensemble.toml"),
    ] {
        let (paper, ensemble) = (read(paper), read(ensemble));
        let cases = |t: &toml::Table| t["case"].as_array().unwrap().clone();
        let (all, some) = (cases(&paper), cases(&ensemble));
        assert!(some.len() >= 10, "{} cases", some.len());
        for case in &some {
            assert!(
                all.contains(case),
                "{case:?} is not a case of the paper-scale file"
            );
        }
        assert_eq!(ensemble["experiment"]["seeds"].as_integer(), Some(5));
        assert_eq!(ensemble["ring"]["particles"].as_integer(), Some(20_000));
        assert_eq!(strip(paper), strip(ensemble));
    }
}

/// The alignment baseline at CI scale: ten random rings, δA± at the start under both
/// definitions of h. A random ring has no sense of alignment: the excess δA+ − δA− must
/// vanish within the scatter (|mean| below 3 standard errors), under either h.
#[test]
fn a_random_ring_has_no_prograde_excess_under_either_h() {
    let dir = scratch("baseline");
    let file = root().join("experiments/alignment_baseline.toml");
    let mut o = opts(&dir, None, &[], &[]);
    o.cases = None;
    repro::alignments::repro(&file, &root(), &o).unwrap();
    let frame = parquet(&dir.join("alignment_baseline.parquet"));
    assert_eq!(frame.height(), 10);
    let col = |name: &str| -> Vec<f64> {
        frame
            .column(name)
            .unwrap()
            .f64()
            .unwrap()
            .clone()
            .into_no_null_iter()
            .collect()
    };
    for h in ["", "_exact_count_h"] {
        let pro = col(&format!("initial_prograde_pct{h}"));
        let retro = col(&format!("initial_retrograde_pct{h}"));
        let d = diagnostics::stats::Ensemble::paired_difference(&pro, &retro);
        assert!(
            d.mean.abs() < 3.0 * d.standard_error,
            "h{h}: excess {} ± {}",
            d.mean,
            d.standard_error
        );
        let all = diagnostics::stats::Ensemble::of(&pro);
        assert!(all.mean > 5.0 && all.mean < 40.0, "h{h}: δA+ {}", all.mean);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The planet disc as an ensemble (a 3000-particle, 6-yr disc): realisation 1 is the file's
/// run, each realisation has its checkpoint and resumes from it, and the markdown judges the
/// paper's B-versus-NK claim on the paired wake contrasts.
/// fig5.toml at 3000 particles for 6 yr, written into `dir` as `name`.
fn tiny_planet_file(dir: &Path, name: &str, temperature: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let text = std::fs::read_to_string(root().join("experiments/fig5.toml"))
        .unwrap()
        .replace("particles = 500000", "particles = 3000")
        .replace("duration_years = 470.0", "duration_years = 6.0")
        .replace(
            "checkpoint_interval_years = 10.0",
            "checkpoint_interval_years = 2.0",
        )
        .replace(
            "snapshot_interval_years = 47.0",
            "snapshot_interval_years = 3.0",
        )
        .replace(
            "temperature = 10.0 ",
            &format!("temperature = {temperature} "),
        );
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn planet_disc_realisations_checkpoint_resume_and_pair() {
    let dir = scratch("planet");
    let file = tiny_planet_file(&dir, "tiny.toml", "10.0");
    let run = |out: &str, seeds: Option<usize>, cases: &[&str], resume: bool| {
        let mut o = opts(&dir.join(out), seeds, cases, &[]);
        o.scale = Scale::Paper;
        o.resume = resume;
        repro::planet_disc::repro(&file, &root(), &o).unwrap()
    };
    let (md, results) = run("ens", Some(2), &["B", "NK"], false);
    let labels: Vec<&str> = results.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["B #1", "B #2", "NK #1", "NK #2"]);
    assert_eq!(results[0].seed, 20100415);
    assert_eq!(results[1].seed, repro::rng::realisation_seed(20100415, 1));
    for label in &labels {
        let stem = repro::validate::file_label(label);
        let ckpt = dir.join(format!("ens/checkpoints/{stem}.ckpt"));
        assert!(ckpt.exists(), "{}", ckpt.display());
    }
    assert!(md.contains("## Over 2 realisations"), "{md}");
    assert!(
        md.contains("| NK's spirals better defined than B's (Sect. 7) | NK α=1.0 > B α=1.0 |"),
        "{md}"
    );
    let frame = parquet(&dir.join("ens/fig5.parquet"));
    assert_eq!(frame.height(), 4);
    let gap = |f: &DataFrame| -> Vec<f64> {
        f.column("gap_depth")
            .unwrap()
            .f64()
            .unwrap()
            .clone()
            .into_no_null_iter()
            .collect()
    };
    assert_ne!(gap(&frame)[0], gap(&frame)[1]);
    // Every realisation is tabulated again from its final checkpoint.
    let (_, resumed) = run("ens", Some(2), &["B #2"], true);
    assert_eq!(resumed.len(), 1);
    assert_eq!(resumed[0].resumed_from_years, Some(6.0));
    assert_eq!(resumed[0].final_position, results[1].final_position);
    // Realisation 1 is the file's own run, bit for bit.
    let (_, single) = run("single", None, &["B"], false);
    assert_eq!(single[0].label, "B");
    assert_eq!(single[0].final_position, results[0].final_position);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A finished realisation whose particles are gone comes back from its record, bit for bit,
/// whichever build made it; a record of other parameters or other engine arithmetic is
/// refused, and the first realisation of a case, whose Σ map is drawn, comes from one only
/// with the map file beside it.
#[test]
fn a_planet_disc_realisation_comes_back_from_its_record() {
    let dir = scratch("planet-records");
    let file = tiny_planet_file(&dir, "tiny.toml", "10.0");
    let run = |file: &Path, out: &str, cases: &[&str], resume: bool, merge: &[PathBuf]| {
        let mut o = opts(&dir.join(out), Some(3), cases, merge);
        o.scale = Scale::Paper;
        o.resume = resume;
        repro::planet_disc::repro(file, &root(), &o)
    };
    // A part that ran B #3, whose seed is above i64::MAX (the record keeps it exactly).
    let (_, ran) = run(&file, "part", &["B #3"], false, &[]).unwrap();
    assert!(ran[0].seed > i64::MAX as u64);
    let part = dir.join("part");
    let record = repro::planet_disc::record::path(&part, "B #3");
    assert!(record.exists(), "{}", record.display());
    // Its particles are gone, and its run.toml names another build.
    std::fs::remove_dir_all(part.join("checkpoints")).unwrap();
    std::fs::remove_dir_all(part.join("snapshots")).unwrap();
    let run_toml = std::fs::read_to_string(part.join("run.toml")).unwrap();
    let commit = format!("git_commit = \"{}\"", repro::runner::git_commit());
    assert!(run_toml.contains(&commit), "{run_toml}");
    std::fs::write(
        part.join("run.toml"),
        run_toml.replace(&commit, "git_commit = \"another build\""),
    )
    .unwrap();
    // Merged beside B #1, run here: B #3 is tabulated from its record.
    let (md, merged) = run(
        &file,
        "whole",
        &["B #1", "B #3"],
        false,
        std::slice::from_ref(&part),
    )
    .unwrap();
    assert_eq!(merged[1].label, "B #3");
    assert!(merged[1].final_position.is_empty());
    assert_eq!(merged[1].numbers, ran[0].numbers);
    assert_eq!(merged[1].profile_end, ran[0].profile_end);
    assert_eq!(merged[1].seed, ran[0].seed);
    assert_eq!(
        merged[1].total_particle_updates,
        ran[0].total_particle_updates
    );
    assert_eq!(
        merged[1].wall_seconds.to_bits(),
        ran[0].wall_seconds.to_bits()
    );
    assert!(md.contains("## Over 2 realisations"), "{md}");
    let frame = parquet(&dir.join("whole/fig5.parquet"));
    let gap: Vec<f64> = frame
        .column("gap_depth")
        .unwrap()
        .f64()
        .unwrap()
        .clone()
        .into_no_null_iter()
        .collect();
    assert_eq!(gap[1].to_bits(), ran[0].numbers.gap_depth.to_bits());
    // Alone, B #3 is the first realisation of its case, and its Σ map comes from the map
    // file beside its record, value for value.
    let (_, alone) = run(
        &file,
        "alone",
        &["B #3"],
        false,
        std::slice::from_ref(&part),
    )
    .unwrap();
    assert!(alone[0].final_position.is_empty());
    assert_eq!(alone[0].sigma_map, ran[0].sigma_map);
    assert!(
        ran[0]
            .sigma_map
            .as_ref()
            .is_some_and(|g| g.value.iter().any(|&v| v > 0.0))
    );
    // Without its map file (a record written before maps were kept) it cannot be drawn,
    // and the run says so before it runs any other case (NK #1 here), not after.
    std::fs::remove_file(repro::planet_disc::record::map_path(&record)).unwrap();
    let err = run(
        &file,
        "alone_without_map",
        &["B #3", "NK #1"],
        false,
        std::slice::from_ref(&part),
    )
    .unwrap_err();
    assert!(format!("{err:#}").contains("has no Σ map"), "{err:#}");
    assert!(
        !dir.join("alone_without_map/checkpoints/NK_.1.ckpt")
            .exists(),
        "NK #1 ran before the missing map was reported"
    );
    // A record of other parameters is refused, naming the file.
    let warmer = tiny_planet_file(&dir, "warmer.toml", "20.0");
    let other = dir.join("other");
    let copy = repro::planet_disc::record::path(&other, "B #3");
    std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
    std::fs::copy(&record, &copy).unwrap();
    let err = run(&warmer, "other", &["B #3"], true, &[]).unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("recorded under other parameters") && msg.contains("B_.3.toml"),
        "{msg}"
    );
    // So is one of other engine arithmetic.
    let text = std::fs::read_to_string(&record).unwrap();
    let engine = text
        .lines()
        .find(|l| l.starts_with("engine = "))
        .expect("an engine digest")
        .to_owned();
    std::fs::write(
        &record,
        text.replace(&engine, "engine = \"0000000000000000\""),
    )
    .unwrap();
    let err = run(&file, "part", &["B #3"], true, &[]).unwrap_err();
    assert!(
        format!("{err:#}").contains("engine of other arithmetic"),
        "{err:#}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
