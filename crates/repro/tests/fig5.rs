//! Figure 5 at a tiny scale: a run interrupted after some blocks and resumed from its
//! checkpoint ends bit-identical to an uninterrupted run, and the outputs are written.

use polars::prelude::SerReader;
use repro::Scale;
use repro::planet_disc::{Interrupted, PlanetExperiment, run_case};
use std::path::Path;

mod common;
use common::root;

/// The fig5 experiment shrunk further than its CI scale, so that three runs of a case stay
/// within seconds: 3000 particles, 6 yr.
fn tiny() -> PlanetExperiment {
    let file = root().join("experiments/fig5.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut exp = PlanetExperiment::parse(&text, &file)
        .unwrap()
        .at_scale(Scale::Ci);
    exp.disc.particles = 3000;
    exp.physics.duration_years = 6.0;
    exp.output.checkpoint_interval_years = 2.0;
    exp.output.snapshot_interval_years = 3.0;
    exp
}

#[test]
fn an_interrupted_and_resumed_run_is_bit_identical() {
    let exp = tiny();
    let bar = indicatif::ProgressBar::hidden();
    let base = std::env::temp_dir().join(format!("sph-av-test-fig5-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    for case in &exp.cases {
        let whole = run_case(&exp, case, 5, &base.join("whole"), false, None, &bar).unwrap();
        assert_eq!(whole.resumed_from_years, None);
        let dir = base.join("split");
        let err = run_case(&exp, case, 5, &dir, false, Some(3), &bar).unwrap_err();
        let stop = err.downcast_ref::<Interrupted>().expect("an interruption");
        assert_eq!(stop.years, 3.0);
        let resumed = run_case(&exp, case, 5, &dir, true, None, &bar).unwrap();
        assert_eq!(resumed.resumed_from_years, Some(3.0));
        assert_eq!(
            whole.final_position, resumed.final_position,
            "{}",
            case.label
        );
        assert_eq!(whole.final_velocity, resumed.final_velocity);
        assert_eq!(whole.final_smoothing_length, resumed.final_smoothing_length);
        assert_eq!(whole.final_multiplier, resumed.final_multiplier);
        assert_eq!(
            whole.accreted_planet.to_bits(),
            resumed.accreted_planet.to_bits()
        );
        // The dissipation split too: a resumed run, which has no neighbour lists at its
        // end, measures it on the same refreshed state.
        assert_eq!(whole.numbers, resumed.numbers, "{}", case.label);
        assert!(whole.numbers.dissipation_away.linear > 0.0);
        // The timings span both parts of the run: every update since t = 0 is timed (the
        // uninterrupted run's steps and its initial computation of every particle), though
        // this process took only those after the resume.
        assert_eq!(resumed.timed_updates, whole.timed_updates);
        assert_eq!(
            whole.timed_updates,
            whole.particle_updates + exp.disc.particles as u64
        );
        assert!(resumed.timed_updates > resumed.particle_updates);
        // Snapshots with the column names SPH tools expect.
        let snap = dir
            .join("snapshots")
            .join(format!("{}_t0006.0yr.parquet", case.label));
        let f = std::fs::File::open(&snap).unwrap_or_else(|_| panic!("{}", snap.display()));
        use polars::prelude::SerReader;
        let frame = polars::prelude::ParquetReader::new(f).finish().unwrap();
        for c in ["x", "y", "vx", "vy", "h", "rho", "m"] {
            assert!(frame.column(c).is_ok(), "snapshot lacks `{c}`");
        }
        assert_eq!(frame.height(), resumed.final_position.len());
    }
    // A checkpoint of other parameters is refused, not silently resumed.
    let mut other = exp.clone();
    other.physics.temperature = 20.0;
    let err = run_case(
        &other,
        &other.cases[0],
        5,
        &base.join("split"),
        true,
        None,
        &bar,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("fingerprint"), "{err}");
}

/// The whole pipeline at the file's CI scale: maps, profiles, the table; a snapshot of the
/// numbers (3 significant digits) and what must hold whatever they are.
#[test]
fn fig5_at_ci_scale() {
    use repro::report::significant;
    let out = std::env::temp_dir().join(format!("sph-av-test-fig5ci-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = repro::runner::RunOptions {
        scale: Scale::Ci,
        out: Some(out.clone()),
        progress: false,
        ..Default::default()
    };
    let (md, results) =
        repro::planet_disc::repro(&root().join("experiments/fig5.toml"), &root(), &opts).unwrap();
    for f in [
        "fig5.png",
        "fig5.svg",
        "profiles.png",
        "profiles.svg",
        "fig5.csv",
        "fig5.parquet",
        "fig5.md",
        "run.toml",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} was not written"));
        assert!(meta.len() > 100, "{f} is nearly empty");
    }
    // The table carries what the resolution study reads.
    let table =
        polars::prelude::ParquetReader::new(std::fs::File::open(out.join("fig5.parquet")).unwrap())
            .finish()
            .unwrap();
    for column in [
        "particles",
        "particle_updates",
        "updates_per_particle_year",
        "wake_contrast_8.5au",
    ] {
        assert!(
            table.column(column).is_ok(),
            "fig5.parquet has no `{column}`"
        );
    }
    // Each case's snapshots at the file's cadence and at the end.
    let snapshots = std::fs::read_dir(out.join("snapshots")).unwrap().count();
    assert!(snapshots >= 3, "{snapshots} snapshots");
    common::assert_snapshots(&out.join("snapshots"), snapshots, 5000..=6000);
    assert!(std::fs::metadata(out.join("fig5.svg")).unwrap().len() < 4_000_000);
    assert!(md.contains("| NK |"));
    let text = std::fs::read_to_string(root().join("experiments/fig5.toml")).unwrap();
    let exp = PlanetExperiment::parse(&text, Path::new("fig5.toml"))
        .unwrap()
        .at_scale(Scale::Ci);
    let mut snap = String::from(
        "case,gap_floor,width_half_depth,h_at_orbit,gap_depth,gap_width,wakes,f_away,f_wake,quadratic_share_away,quadratic_share_wake,accreted\n",
    );
    for r in &results {
        // Mass is conserved: what is not in the disc was accreted.
        let disc: f64 = r.final_mass.iter().sum();
        let total = disc + r.accreted_planet + r.accreted_star;
        assert!((total - exp.disc.total_mass).abs() < 1e-12 * exp.disc.total_mass);
        assert!(
            r.final_multiplier
                .iter()
                .all(|f| f.is_finite() && *f >= 0.0)
        );
        let n = &r.numbers;
        // Every switch here scales β μ² by f̄ < 1 somewhere (Eq. 2), so the quadratic term
        // unswitched would dissipate more than the run's, in the wake and away from it.
        for d in [&n.dissipation_away, &n.dissipation_wake] {
            assert!(d.linear > 0.0 && d.quadratic > 0.0, "{}: {d:?}", r.label);
            assert!(d.quadratic_unswitched > d.quadratic, "{}: {d:?}", r.label);
        }
        // The gap's floor is a trough's minimum, no deeper than the lowest bin beside the
        // orbit and, where both troughs exist, the lower of the two.
        let gap = n.gap.expect("a new run measures the troughs");
        let floor = gap.depth().expect("a trough on each side at CI scale");
        assert!(floor <= gap.inner.unwrap().minimum && floor <= gap.outer.unwrap().minimum);
        snap.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.label,
            significant(floor, 3),
            significant(gap.width_half_depth, 3),
            significant(n.smoothing_length_at_orbit, 3),
            significant(n.gap_depth, 3),
            significant(n.gap_width, 3),
            n.wake_contrast
                .iter()
                .map(|c| significant(*c, 3))
                .collect::<Vec<_>>()
                .join(" "),
            significant(n.multiplier_away, 3),
            significant(n.multiplier_wake, 3),
            significant(n.dissipation_away.quadratic_share(), 3),
            significant(n.dissipation_wake.quadratic_share(), 3),
            r.accreted_particles
        ));
    }
    insta::assert_snapshot!("fig5_ci", snap);

    // The progress maps of the run's snapshots: the last snapshot is the final state, so its
    // numbers are the finished cases' to the last bit (same particles, same measures).
    let seed = exp.experiment.seed;
    let progress = out.join("progress");
    let md =
        repro::planet_disc::progress::progress(&exp, seed, std::slice::from_ref(&out), &progress)
            .unwrap();
    let table = polars::prelude::CsvReadOptions::default()
        .try_into_reader_with_file_path(Some(progress.join("progress.csv")))
        .unwrap()
        .finish()
        .unwrap();
    let column = |name: &str| -> Vec<f64> {
        let c = table.column(name).unwrap().f64().unwrap().clone();
        c.iter().map(|v| v.unwrap()).collect()
    };
    let end = exp.physics.duration_years;
    let (times, depth, f_away) = (
        column("time_yr"),
        column("gap_depth"),
        column("mean_multiplier_away"),
    );
    let cases = table.column("case").unwrap().str().unwrap().clone();
    for r in &results {
        let row = (0..table.height())
            .find(|&k| times[k] == end && cases.get(k) == Some(r.label.as_str()))
            .unwrap_or_else(|| panic!("no progress row of {} at {end} yr", r.label));
        assert_eq!(
            depth[row].to_bits(),
            r.numbers.gap_depth.to_bits(),
            "{}",
            r.label
        );
        assert_eq!(
            f_away[row].to_bits(),
            r.numbers.multiplier_away.to_bits(),
            "{}",
            r.label
        );
        assert!(md.contains(&format!("| {end:.0} | {} |", r.label)), "{md}");
    }
    let png = progress.join(format!("fig5_t{end:04.0}yr.png"));
    assert!(
        std::fs::metadata(&png).is_ok_and(|m| m.len() > 10_000),
        "{}",
        png.display()
    );
}

/// fig5_reduced.toml (50 000 particles), fig5_100k.toml and fig5_200k.toml are fig5.toml
/// with fewer particles: a parameter changed in one file and not another would make a step
/// of the resolution study a different experiment.
#[test]
fn the_reduced_files_differ_from_fig5_only_in_particles_and_name() {
    let read = |name: &str| -> toml::Table {
        let text = std::fs::read_to_string(root().join("experiments").join(name)).unwrap();
        toml::from_str(&text).unwrap()
    };
    let particles = |t: &toml::Table| t["disc"]["particles"].as_integer().unwrap();
    let strip = |mut t: toml::Table| {
        t["disc"].as_table_mut().unwrap().remove("particles");
        let e = t["experiment"].as_table_mut().unwrap();
        e.remove("name");
        e.remove("description");
        t
    };
    let paper = read("fig5.toml");
    assert_eq!(particles(&paper), 500_000);
    let paper = strip(paper);
    for (file, n) in [
        ("fig5_reduced.toml", 50_000),
        ("fig5_100k.toml", 100_000),
        ("fig5_200k.toml", 200_000),
    ] {
        let reduced = read(file);
        assert_eq!(particles(&reduced), n, "{file}");
        assert_eq!(paper, strip(reduced), "{file}");
    }
}

/// fig5_eq2_pair.toml is fig5_reduced.toml with its B and NK cases alone, so that its runs
/// are realisation 1 of fig5_reduced's (the same disc), but for the time integration: the
/// pair keeps the in-step scheme its committed runs were made with, so that the two folders
/// set the schemes side by side on one disc.
#[test]
fn the_paired_file_is_fig5_reduced_with_b_and_nk_only() {
    let read = |name: &str| -> toml::Table {
        let text = std::fs::read_to_string(root().join("experiments").join(name)).unwrap();
        toml::from_str(&text).unwrap()
    };
    let strip = |mut t: toml::Table| {
        let e = t["experiment"].as_table_mut().unwrap();
        e.remove("name");
        e.remove("description");
        let cases = t["case"].as_array_mut().unwrap();
        cases.retain(|c| ["B", "NK"].contains(&c["label"].as_str().unwrap()));
        assert_eq!(cases.len(), 2);
        let numerics = t["numerics"].as_table_mut().unwrap();
        numerics.remove("point_mass_forces");
        numerics.remove("courant_signal");
        t
    };
    let scheme = |t: &toml::Table| {
        let n = &t["numerics"];
        let name = |key: &str| n[key].as_str().map(str::to_owned);
        (name("point_mass_forces"), name("courant_signal"))
    };
    assert_eq!(
        scheme(&read("fig5_eq2_pair.toml")),
        (Some("in_step".to_owned()), Some("monaghan".to_owned()))
    );
    assert_eq!(
        scheme(&read("fig5_reduced.toml")),
        (Some("substepped".to_owned()), Some("phantom".to_owned()))
    );
    assert_eq!(
        strip(read("fig5_reduced.toml")),
        strip(read("fig5_eq2_pair.toml"))
    );
}

/// `--case` picks which cases run, not what the experiment is: a case's checkpoint written
/// in a run of every case is resumed by a later run of that case alone.
#[test]
fn a_case_resumes_whichever_cases_ran_beside_it() {
    let exp = tiny();
    let case = &exp.cases[1];
    let bar = indicatif::ProgressBar::hidden();
    let dir = std::env::temp_dir().join(format!("sph-av-test-fig5case-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let err = run_case(&exp, case, 5, &dir, false, Some(3), &bar).unwrap_err();
    assert!(err.downcast_ref::<Interrupted>().is_some());
    // The same experiment as a file (tiny()'s values at the file's paper scale).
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
        );
    let file = dir.join("tiny.toml");
    std::fs::write(&file, text).unwrap();
    let opts = repro::runner::RunOptions {
        scale: Scale::Paper,
        out: Some(dir.clone()),
        progress: false,
        seed: Some(5),
        cases: Some(vec![case.label.clone()]),
        resume: true,
        ..Default::default()
    };
    let (md, results) = repro::planet_disc::repro(&file, &root(), &opts).unwrap();
    assert_eq!(results.len(), 1);
    assert_eq!(results[0].label, case.label);
    assert_eq!(results[0].resumed_from_years, Some(3.0));
    assert!(md.contains("(resumed at 3 yr)"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--stop-at-years 2` stops every selected case at 2 yr with a checkpoint and tabulates
/// nothing; `resume_realisation` reads the simulation back at that time, and a run with
/// `--resume` then continues each case from 2 yr to its end.
#[test]
fn a_stop_time_stops_every_case_and_leaves_a_resumable_checkpoint() {
    let dir = std::env::temp_dir().join(format!("sph-av-test-fig5stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("experiments/fig5.toml"))
        .unwrap()
        .replace("particles = 500000", "particles = 3000")
        .replace("duration_years = 470.0", "duration_years = 6.0");
    let file = dir.join("tiny.toml");
    std::fs::write(&file, text).unwrap();
    let labels = vec!["B".to_owned(), "NK".to_owned()];
    let opts = repro::runner::RunOptions {
        scale: Scale::Paper,
        out: Some(dir.clone()),
        progress: false,
        seed: Some(5),
        cases: Some(labels.clone()),
        stop_at_years: Some(2.0),
        ..Default::default()
    };
    let err = repro::planet_disc::repro(&file, &root(), &opts).unwrap_err();
    let stopped = err
        .downcast_ref::<repro::planet_disc::StoppedAt>()
        .unwrap_or_else(|| panic!("not a stop: {err:#}"));
    assert_eq!(
        stopped.0.matches("stopped at t = 2 yr").count(),
        2,
        "{}",
        stopped.0
    );
    assert!(!dir.join("fig5.md").exists());
    let parsed = PlanetExperiment::parse(&std::fs::read_to_string(&file).unwrap(), &file).unwrap();
    for case in parsed.cases.iter().filter(|c| labels.contains(&c.label)) {
        let sim = repro::planet_disc::resume_realisation(&parsed, case, 0, 5, &dir).unwrap();
        let years = sph_core::units::code_to_years(sim.time());
        assert!((years - 2.0).abs() < 1e-9, "{}: {years} yr", case.label);
    }
    let resumed = repro::runner::RunOptions {
        stop_at_years: None,
        resume: true,
        ..opts
    };
    let (_, results) = repro::planet_disc::repro(&file, &root(), &resumed).unwrap();
    assert_eq!(results.len(), 2);
    assert!(results.iter().all(|r| r.resumed_from_years == Some(2.0)));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[planet] motion = "integrated"`: star and planet are bodies about their barycentre, and
/// both feel the disc. After 6 yr (a fifth of an orbit) the planet is where the two-body
/// circle puts it, x = M_*/(M_* + M_p) a (cos Ωt, sin Ωt), to within 2 % of a: what moves it
/// off the circle is the disc's pull, at most M_disc/M_* = 1 % of the star's, and leapfrog's
/// error at 1/200 of an orbit per step (1e-3 over this time).
#[test]
fn an_integrated_planet_follows_its_two_body_orbit() {
    let mut exp = tiny();
    exp.planet.motion = repro::planet_disc::PlanetMotion::Integrated;
    let bar = indicatif::ProgressBar::hidden();
    let dir = std::env::temp_dir().join(format!("sph-av-test-fig5-int-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let result = run_case(&exp, &exp.cases[0], 5, &dir, false, None, &bar).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let (m, _) = exp.planet_mass_and_hill_radius();
    let (m_star, a) = (exp.disc.star_mass, exp.planet.orbit_radius);
    let omega = ((m_star + m) / a.powi(3)).sqrt();
    let t = sph_core::units::years_to_code(exp.physics.duration_years);
    let r = m_star / (m_star + m) * a;
    let circle = sph_core::Vector::<2>::new(r * (omega * t).cos(), r * (omega * t).sin());
    let off = (result.planet_position - circle).norm() / a;
    eprintln!(
        "planet at ({:.4}, {:.4}), two-body circle ({:.4}, {:.4}): off by {off:.2e} a",
        result.planet_position[0], result.planet_position[1], circle[0], circle[1]
    );
    // (A planet left at its start would be 1.1 a off: Ωt = 1.19 rad.)
    assert!(off < 0.02, "{off}");
}

/// The checkpoint fingerprint (the experiment's Debug text) spells `[planet]` as before the
/// `motion` field existed while it is "circular", so older checkpoints of circular runs stay
/// valid, and names the motion when it is "integrated", so the two never share one.
#[test]
fn the_planet_motion_enters_the_fingerprint_only_when_integrated() {
    let exp = tiny();
    let circular = format!("{:?}", exp.planet);
    assert_eq!(
        circular,
        format!(
            "Planet {{ mass_jupiter: {:?}, orbit_radius: {:?}, softening_hill: {:?}, accretion_hill: {:?} }}",
            exp.planet.mass_jupiter,
            exp.planet.orbit_radius,
            exp.planet.softening_hill,
            exp.planet.accretion_hill
        )
    );
    let mut integrated = exp.clone();
    integrated.planet.motion = repro::planet_disc::PlanetMotion::Integrated;
    let text = format!("{:?}", integrated.planet);
    assert!(text.contains("motion: Integrated"), "{text}");
}

/// What would go silent or fail only at the end of a long run is refused before it: a wake
/// circle outside the disc (no gas on it: its contrast is 0/0), a map that does not reach
/// the disc, cells too coarse to resolve it (the Σ maps come out empty), or annuli too
/// coarse to resolve the gap. Each error names the field and its allowed range.
#[test]
fn check_refuses_wakes_outside_the_disc_and_maps_that_miss_it() {
    let file = root().join("experiments/fig5.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(repro::kinds::check_text(&text, &file).is_ok());
    for (from, to, field) in [
        (
            "wake_radii = [8.5,",
            "wake_radii = [3.0,",
            "output.wake_radii[0]",
        ),
        (
            "9.0, 11.0, 11.5]",
            "9.0, 11.0, 15.5]",
            "output.wake_radii[3]",
        ),
        ("map_extent = 16.0", "map_extent = 4.0", "output.map_extent"),
        ("map_cells = 300", "map_cells = 16", "output.map_cells"),
        // Σ(R) over 3 to 17 au in 20 annuli of 0.7 au, wider than R_H = 0.683 au: the gap's
        // floor and widths would be one annulus's (21 annuli are allowed, tested below).
        (
            "profile_bins = 60",
            "profile_bins = 20",
            "output.profile_bins",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        // 16 cells over [-16, 16]² au are 2 au wide, within a quarter of the disc's 10 au:
        // over [-100, 100]² they are 12.5 au, wider than the disc.
        let bad = text
            .replacen(from, to, 1)
            .replacen("map_cells = 16", "map_cells = 16\nmap_extent = 100.0", 1)
            .replacen("map_extent = 16.0", "", usize::from(to == "map_cells = 16"));
        let err = repro::kinds::check_text(&bad, &file)
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{to}: {err}");
        assert!(err.contains("fig5.toml"), "{to}: {err}");
        assert!(
            err.contains("allowed") || err.contains("at least") || err.contains("each in"),
            "{to}: {err}"
        );
    }
    let fine_enough = text.replacen("profile_bins = 60", "profile_bins = 21", 1);
    assert!(repro::kinds::check_text(&fine_enough, &file).is_ok());
}
