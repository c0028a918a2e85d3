//! The Phantom dump reader on real dumps written by Phantom (`fixtures/phantom/`, see its
//! README), and on cut and corrupted copies of them.

use repro::readers::phantom_dump::{DumpKind, PhantomDump};
use std::io::Cursor;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/phantom")
        .join(name)
}

const FULL_DUMPS: [&str; 3] = ["ring_t0", "ring_discform_t1orbit", "ring_standard_t1orbit"];
const SMALL_DUMP: &str = "ring_small_dump_t0.1orbit";
/// The setup's particle number and disc mass (`disc.setup`: np = 20000, disc_m = 0.1).
const PARTICLES: usize = 20_000;
const DISC_MASS: f64 = 0.1;

#[test]
fn full_dumps_hold_the_setup_s_ring() {
    for name in FULL_DUMPS {
        let dump = PhantomDump::read(&fixture(name)).unwrap();
        assert_eq!(dump.kind, DumpKind::Full, "{name}");
        assert_eq!((dump.int_bytes, dump.real_bytes), (4, 8), "{name}");
        let p = dump.particles(true).unwrap();
        assert_eq!(p.position.len() + p.inactive, PARTICLES, "{name}");
        assert!(
            p.sinks.is_empty(),
            "{name}: the star is an external potential"
        );
        assert_eq!(p.hfact, 1.2, "{name}: discform.in's hfact");
        // The disc mass over the particle number, converted by Phantom's M_sun over ours
        // (1.9891e33 g against 1.98841e33 g: 3.4e-4 above).
        let mass_ratio = 1.9891e30 / sph_core::units::MSUN_KG;
        let expected = DISC_MASS / PARTICLES as f64 * mass_ratio;
        assert!(
            (p.mass[0] / expected - 1.0).abs() < 1e-12,
            "{name}: {}",
            p.mass[0]
        );
        // Every particle within 1 au of the ring's centre orbits the unit mass at the
        // Keplerian speed to 5 %: the pressure correction there, (H/R)² dlnP/dlnR, is up to
        // 3.3 % in v² (1.7 % in v; the Gaussian's steep edges bend v by more), and after an
        // orbit the ring's epicycles add as much. A reader that read velocities from the
        // wrong place or with the wrong width fails by far more.
        let v = p.velocity.as_ref().unwrap();
        let mut tested = 0;
        for (x, v) in p.position.iter().zip(v) {
            let r = x.norm();
            if (r - 10.0).abs() > 1.0 {
                continue;
            }
            tested += 1;
            let v_kepler = (mass_ratio / r).sqrt();
            assert!(
                (v.norm() / v_kepler - 1.0).abs() < 0.05,
                "{name}: |v| {} at R = {r}",
                v.norm()
            );
        }
        assert!(tested > PARTICLES / 3, "{name}: {tested}");
        // The locally isothermal c_s of disc.setup: H/R = c_s/v_K = 0.05 at R_ref = 10 au,
        // c_s ∝ R^(−1/4) (a ratio, free of the units' conversion).
        let c = p.sound_speed.expect("ieos = 3");
        let at = |r: f64| c.at(&nalgebra::SVector::<f64, 3>::new(r, 0.0, 0.0));
        let ten = 10.0 * 1.496e11 / sph_core::units::AU_M;
        let h_over_r = at(ten) / (mass_ratio / ten).sqrt();
        assert!((h_over_r - 0.05).abs() < 1e-9, "{name}: H/R {h_over_r}");
        assert!((at(2.0 * ten) / at(ten) - 2f64.powf(-0.25)).abs() < 1e-12);
        assert_eq!(p.external_force, 1);
        let alpha = p.alpha.as_ref().expect("full dumps hold alpha");
        assert!(alpha.iter().all(|&a| a == 1.0), "{name}: α = α_max = 1");
    }
}

#[test]
fn the_evolved_dumps_are_one_orbit_at_ten_au_later() {
    // discform.in's tmax, one orbit at 10 au of a unit mass: 2π 10^1.5 = 198.6918.
    for name in &FULL_DUMPS[1..] {
        let dump = PhantomDump::read(&fixture(name)).unwrap();
        let t = dump.header_real("time").unwrap();
        assert!(
            (t - 2.0 * std::f64::consts::PI * 10f64.powf(1.5)).abs() < 1e-4,
            "{name}: {t}"
        );
        let p = dump.particles(true).unwrap();
        assert!(p.inactive > 0, "{name}: some particles were accreted");
        // Converted to our units, t is still one orbit at 10 au around the star of the
        // converted mass: the conversion keeps G = 1.
        let star = 1.9891e30 / sph_core::units::MSUN_KG;
        let radius = 1.496e11 / sph_core::units::AU_M * 10.0;
        let period = sph_core::units::kepler_period(radius, star);
        assert!((p.time / period - 1.0).abs() < 1e-6, "{}", p.time / period);
    }
}

#[test]
fn a_small_dump_has_positions_and_h_in_single_precision() {
    let dump = PhantomDump::read(&fixture(SMALL_DUMP)).unwrap();
    assert_eq!(dump.kind, DumpKind::Small);
    assert_eq!(dump.real_bytes, 4);
    let p = dump.particles(false).unwrap();
    assert_eq!(p.position.len(), PARTICLES);
    assert!(p.velocity.is_none());
    let err = dump.particles(true).unwrap_err().to_string();
    assert!(
        err.contains("ring_small_dump_t0.1orbit") && err.contains("small dump"),
        "{err}"
    );
    assert!(!err.contains('\n'));
    // Single-precision positions of the full dump 0.05 orbits before: the ring is where
    // ring_t0 has it (mean radius to 1 %).
    let t0 = PhantomDump::read(&fixture("ring_t0"))
        .unwrap()
        .particles(true)
        .unwrap();
    let mean_r =
        |x: &[nalgebra::SVector<f64, 3>]| x.iter().map(|x| x.norm()).sum::<f64>() / x.len() as f64;
    assert!((mean_r(&p.position) / mean_r(&t0.position) - 1.0).abs() < 0.01);
}

/// Reads `bytes` as the dump `name`.
fn read_bytes(name: &str, bytes: Vec<u8>) -> Result<PhantomDump, String> {
    let n = bytes.len() as u64;
    PhantomDump::from_reader(Cursor::new(bytes), n, Path::new(name)).map_err(|e| e.to_string())
}

fn assert_one_line_naming(err: &str, name: &str) {
    assert!(err.starts_with(&format!("{name}: ")), "{err}");
    assert!(!err.contains('\n'), "{err}");
}

#[test]
fn every_cut_copy_is_refused_in_one_line() {
    for name in ["ring_t0", SMALL_DUMP] {
        let whole = std::fs::read(fixture(name)).unwrap();
        // Every cut inside the capture pattern, the identifier and the header, and one in
        // every 997 bytes beyond (inside arrays and on record markers).
        let cuts = (0..4000).chain((4000..whole.len()).step_by(997));
        for cut in cuts {
            let err = read_bytes(name, whole[..cut].to_vec())
                .err()
                .unwrap_or_else(|| panic!("{name} cut at {cut} was read"));
            assert_one_line_naming(&err, name);
            assert!(
                err.contains("truncated") || err.contains("not a Phantom dump"),
                "cut at {cut}: {err}"
            );
        }
    }
    // On disk, through `read`.
    let dir = std::env::temp_dir().join(format!("phantom-dump-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cut = dir.join("ring_t0_cut");
    let whole = std::fs::read(fixture("ring_t0")).unwrap();
    std::fs::write(&cut, &whole[..whole.len() / 2]).unwrap();
    let err = PhantomDump::read(&cut).unwrap_err().to_string();
    assert_one_line_naming(&err, &cut.display().to_string());
    assert!(err.contains("truncated"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_damaged_record_marker_is_named() {
    let whole = std::fs::read(fixture("ring_t0")).unwrap();
    // The second record (the identifier) starts at byte 32 (4 + 24 + 4); its end marker
    // at 32 + 4 + 100. Changing it makes the two markers disagree.
    let mut bad = whole.clone();
    bad[136] ^= 0x01;
    let err = read_bytes("ring_t0", bad).unwrap_err();
    assert!(
        err.contains("damaged") && err.contains("file identifier"),
        "{err}"
    );
    // A marker of an array record changed to claim more than the file holds.
    let mut bad = whole.clone();
    let n = bad.len();
    let last = u32::from_le_bytes(bad[n - 4..].try_into().unwrap()) as usize;
    bad[n - 8 - last..n - 4 - last].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = read_bytes("ring_t0", bad).unwrap_err();
    assert!(
        err.contains("truncated") || err.contains("damaged"),
        "{err}"
    );
}

#[test]
fn corrupted_bytes_never_panic() {
    // Every byte of the header changed, one at a time, and bytes across the arrays: each
    // copy is read or refused with one line, never a panic; a NaN written into a position
    // is refused by name.
    let whole = std::fs::read(fixture(SMALL_DUMP)).unwrap();
    let positions: Vec<usize> = (0..3000).chain((3000..whole.len()).step_by(211)).collect();
    for &k in &positions {
        for flip in [0x01u8, 0x80, 0xff] {
            let mut bad = whole.clone();
            bad[k] ^= flip;
            match read_bytes(SMALL_DUMP, bad) {
                Ok(dump) => {
                    if let Err(e) = dump.particles(false) {
                        assert_one_line_naming(&e.to_string(), SMALL_DUMP);
                    }
                }
                Err(e) => assert_one_line_naming(&e, SMALL_DUMP),
            }
        }
    }
    // x of the first particle: the first real4 array after its tag.
    let dump = read_bytes(SMALL_DUMP, whole.clone()).unwrap();
    assert_eq!(dump.gas.columns[0].0, "x");
    let mut record = [b' '; 20];
    record[..4].copy_from_slice(&16u32.to_le_bytes());
    record[4] = b'x';
    let tag = whole.windows(20).position(|w| w == record).unwrap() + 4;
    let mut bad = whole.clone();
    bad[tag + 16 + 8..tag + 16 + 12].copy_from_slice(&f32::NAN.to_le_bytes());
    let err = read_bytes(SMALL_DUMP, bad)
        .unwrap()
        .particles(false)
        .unwrap_err()
        .to_string();
    assert!(err.contains("particle 1 has a non-finite x/y/z"), "{err}");
}

#[test]
fn other_files_are_not_dumps() {
    for name in ["README.md", "discform.in", "sigma_grid.dat"] {
        let err = PhantomDump::read(&fixture(name)).unwrap_err().to_string();
        assert!(err.contains("not a Phantom dump"), "{err}");
    }
    let err = read_bytes("empty", Vec::new()).unwrap_err();
    assert_eq!(
        err,
        "empty: not a Phantom dump: 0 bytes, too short for the capture pattern"
    );
}

#[test]
fn phantoms_default_build_keeps_an_alpha_where_its_input_asks_for_none() {
    // noav.in sets α = α_max = 0, but the default build (Cullen & Dehnen's switch compiled
    // in) starts each α_i from the dump's, 1 in ring_t0, and lets it decay on the switch's
    // time scale: after one orbit α_i is still 0.33-0.85, 0.45 on average. That run is not
    // one without AV.
    let noav = PhantomDump::read(&fixture("ring_noav_t1orbit"))
        .unwrap()
        .particles(true)
        .unwrap();
    let alpha = noav.alpha.expect("the default build writes alpha");
    let mean = alpha.iter().sum::<f64>() / alpha.len() as f64;
    assert!((0.4..0.5).contains(&mean), "{mean}");
    assert!(alpha.iter().all(|&a| a > 0.3), "every α_i above 0.3");
    // The constant-α build (CONST_AV) writes no alpha array: its α is the input's.
    for name in [
        "const_av/ring_noav_step",
        "const_av/ring_noav_t1orbit",
        "const_av/ring_discform_t1orbit",
    ] {
        let p = PhantomDump::read(&fixture(name))
            .unwrap()
            .particles(true)
            .unwrap();
        assert!(p.alpha.is_none(), "{name}");
        // Particles keep their identity and their place in the file.
        assert_eq!(p.iorig.len() + p.inactive_iorig.len(), PARTICLES, "{name}");
        assert!(p.iorig.windows(2).all(|w| w[0] < w[1]), "{name}");
    }
}

#[test]
fn accreted_particles_are_named_by_their_identity() {
    let p = PhantomDump::read(&fixture("ring_discform_t1orbit"))
        .unwrap()
        .particles(true)
        .unwrap();
    assert_eq!(p.inactive_iorig.len(), p.inactive);
    assert!(p.inactive_iorig.iter().all(|k| !p.iorig.contains(k)));
    let mut all: Vec<i64> = p.iorig.iter().chain(&p.inactive_iorig).copied().collect();
    all.sort_unstable();
    assert_eq!(all, (1..=PARTICLES as i64).collect::<Vec<_>>());
}
