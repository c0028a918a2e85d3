//! The alignment diagnostic on point sets whose answer is known.
use diagnostics::alignment::{
    AlignmentParams, Membership, alignments, coefficients, correlation, rotation_sense,
};
use sph_core::Vector;

/// Points on a straight line correlate perfectly: cc = +1 for a positive slope, −1 for a
/// negative one, whatever the angle (short of the axes, where one spread vanishes).
#[test]
fn points_on_a_line_have_unit_correlation_with_the_sign_of_the_slope() {
    for deg in [10.0_f64, 30.0, 45.0, 80.0, 100.0, 170.0] {
        let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
        let pts: Vec<(f64, f64)> = [-0.2, -0.05, 0.1, 0.3]
            .iter()
            .map(|&t| (t * c, t * s))
            .collect();
        let cc = correlation(&pts).unwrap();
        let expected = (c * s).signum();
        assert!((cc - expected).abs() < 1e-12, "{deg}°: cc = {cc}");
    }
    assert_eq!(correlation(&[(0.0, 0.0), (1.0, 1.0)]), None);
    assert_eq!(correlation(&[(0.0, 1.0), (1.0, 1.0), (2.0, 1.0)]), None);
}

/// A line of particles through (10, 0) whose outer end leads in an anticlockwise disc is a
/// prograde alignment; the same line in a clockwise disc is retrograde.
#[test]
fn a_leading_line_is_prograde_in_the_sense_of_rotation() {
    // Along 30° from the radial direction e_R = x̂, so outer (x > 10) points have y > 0.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let pos: Vec<Vector<2>> = [0.0, -0.1, 0.1, 0.2]
        .iter()
        .map(|&t| Vector::<2>::new(10.0 + t * c, t * s))
        .collect();
    let h = vec![1.0; pos.len()];
    for membership in [Membership::IncludeSelf, Membership::NeighboursOnly] {
        let prm = AlignmentParams {
            membership,
            ..Default::default()
        };
        let cc = coefficients(&pos, &h, 1.0, &prm);
        assert!((cc[0].unwrap() - 1.0).abs() < 1e-12);
        let cc = coefficients(&pos, &h, -1.0, &prm);
        assert!((cc[0].unwrap() + 1.0).abs() < 1e-12);
    }
    // With the particle itself excluded, a particle with two close neighbours has no group.
    let three = &pos[..3];
    let only = AlignmentParams {
        membership: Membership::NeighboursOnly,
        ..Default::default()
    };
    assert_eq!(coefficients(three, &h[..3], 1.0, &only)[0], None);
    assert!(coefficients(three, &h[..3], 1.0, &AlignmentParams::default())[0].is_some());
}

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// An isotropic random annulus: uniform in area between 8 and 12 au, 20 000 particles, with
/// h from 50 neighbours (so ≈ 3 within 0.5 h). With no preferred direction, cc averages to 0
/// and prograde and retrograde are equally common. Each cc lies in [−1, 1] with a spread of
/// ≈ 0.6 and neighbouring groups share points, so take ~N/4 independent groups: the
/// standard error of the mean is ≈ 0.6/√5000 ≈ 0.008 and that of δA+ − δA− about 1 point
/// (%). The bounds, 0.03 and 3 points, are ≈ 4σ.
#[test]
fn an_isotropic_random_cloud_has_no_preferred_alignment() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let n = 20_000;
    let (r_in, r_out) = (8.0_f64, 12.0_f64);
    let pos: Vec<Vector<2>> = (0..n)
        .map(|_| {
            let r = (r_in * r_in + (r_out * r_out - r_in * r_in) * rng.uniform()).sqrt();
            let phi = 2.0 * std::f64::consts::PI * rng.uniform();
            Vector::<2>::new(r * phi.cos(), r * phi.sin())
        })
        .collect();
    let area = std::f64::consts::PI * (r_out * r_out - r_in * r_in);
    // 50 neighbours inside 2h: π (2h)² n/A = 50.
    let h = (50.0 * area / (n as f64 * std::f64::consts::PI)).sqrt() / 2.0;
    let hs = vec![h; n];
    for membership in [Membership::IncludeSelf, Membership::NeighboursOnly] {
        let prm = AlignmentParams {
            membership,
            ..Default::default()
        };
        let cc: Vec<f64> = coefficients(&pos, &hs, 1.0, &prm)
            .into_iter()
            .flatten()
            .collect();
        let mean = cc.iter().sum::<f64>() / cc.len() as f64;
        let a = alignments(&pos, &hs, 1.0, &prm);
        eprintln!(
            "{membership:?}: {} groups, mean cc {mean:.4}, δA+ {:.2} %, δA− {:.2} %",
            cc.len(),
            a.prograde_percent,
            a.retrograde_percent
        );
        assert!(cc.len() > n / 4);
        assert!(mean.abs() < 0.03, "mean cc {mean}");
        assert!((a.prograde_percent - a.retrograde_percent).abs() < 3.0);
        assert!(a.prograde_percent > 5.0);
    }
}

/// Mirroring the disc in y (same sense of rotation) turns every prograde group into a
/// retrograde one: the two percentages swap exactly.
#[test]
fn a_mirror_image_swaps_prograde_and_retrograde() {
    let mut rng = Rng(12345);
    let pos: Vec<Vector<2>> = (0..5000)
        .map(|_| Vector::<2>::new(8.0 + 4.0 * rng.uniform(), -2.0 + 4.0 * rng.uniform()))
        .collect();
    let mirror: Vec<Vector<2>> = pos.iter().map(|x| Vector::<2>::new(x[0], -x[1])).collect();
    let h = vec![0.2; pos.len()];
    let prm = AlignmentParams::default();
    let a = alignments(&pos, &h, 1.0, &prm);
    let b = alignments(&mirror, &h, 1.0, &prm);
    assert!(a.prograde_percent > 1.0);
    assert_eq!(a.prograde_percent, b.retrograde_percent);
    assert_eq!(a.retrograde_percent, b.prograde_percent);
}

#[test]
fn the_sense_of_rotation_follows_the_angular_momentum() {
    let pos = vec![Vector::<2>::new(1.0, 0.0), Vector::<2>::new(0.0, 2.0)];
    let ccw = vec![Vector::<2>::new(0.0, 1.0), Vector::<2>::new(-0.5, 0.0)];
    let cw: Vec<Vector<2>> = ccw.iter().map(|v| -v).collect();
    assert_eq!(rotation_sense(&pos, &ccw), 1.0);
    assert_eq!(rotation_sense(&pos, &cw), -1.0);
}
