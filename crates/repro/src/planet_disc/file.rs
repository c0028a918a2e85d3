//! The `planet_disc` experiment file: its tables, their checks, and the engine's configuration
//! and point masses that follow from them.

use crate::config::{ConfigError, DiscSetup, Meta, Numerics, Scale, validate_gas};
use crate::validate::Checker;
use serde::{Deserialize, Serialize};
use sph_core::gravity::{Motion, PointMass};
use sph_core::{SimulationConfig, units};
use std::path::Path;
use switches::SwitchConfig;

/// `[planet]`.
#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Planet {
    /// Jupiter masses.
    pub mass_jupiter: f64,
    /// Orbital radius (au).
    pub orbit_radius: f64,
    /// Plummer softening in Hill radii R_H = a (M_p / 3 M_*)^(1/3).
    pub softening_hill: f64,
    /// Gas within this many Hill radii of the planet is accreted.
    pub accretion_hill: f64,
    /// How the planet and the star move (default: a prescribed circle about a fixed star).
    #[serde(default)]
    pub motion: PlanetMotion,
}

/// As `#[derive(Debug)]` would print it, but without `motion` while it is the default: the
/// checkpoint fingerprint is the experiment's Debug text, and checkpoints written before the
/// field existed (runs of circular orbits) must stay valid.
impl std::fmt::Debug for Planet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Planet");
        d.field("mass_jupiter", &self.mass_jupiter)
            .field("orbit_radius", &self.orbit_radius)
            .field("softening_hill", &self.softening_hill)
            .field("accretion_hill", &self.accretion_hill);
        if self.motion != PlanetMotion::Circular {
            d.field("motion", &self.motion);
        }
        d.finish()
    }
}

/// `[planet] motion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanetMotion {
    /// The star fixed at the origin, the planet on a prescribed circular orbit.
    #[default]
    Circular,
    /// Star and planet integrated as bodies, started on their circular two-body orbit about
    /// the barycentre at the origin; both feel the gas (the disc's pull and the indirect
    /// term are then in the dynamics) and take the mass and momentum they accrete.
    Integrated,
}

/// `[physics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetPhysics {
    pub temperature: f64,
    pub mean_molecular_weight: f64,
    pub beta: f64,
    pub duration_years: f64,
}

/// `[output]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetOutput {
    pub checkpoint_interval_years: f64,
    pub snapshot_interval_years: f64,
    /// Cells per side of the Σ map over [−extent, extent]².
    pub map_cells: usize,
    pub map_extent: f64,
    /// Radial bins of Σ(R).
    pub profile_bins: usize,
    /// Radii (au) along which the wake contrast max Σ(φ)/mean Σ(φ) is measured.
    pub wake_radii: Vec<f64>,
}

/// One `[[case]]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetCase {
    pub label: String,
    pub alpha: f64,
    pub switch: SwitchConfig,
    #[serde(default)]
    pub ours: bool,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetCi {
    pub particles: Option<usize>,
    pub duration_years: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetScales {
    pub ci: PlanetCi,
}

/// An experiment of kind `planet_disc`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetExperiment {
    pub experiment: Meta,
    pub disc: DiscSetup,
    pub planet: Planet,
    pub physics: PlanetPhysics,
    pub numerics: Numerics,
    pub output: PlanetOutput,
    #[serde(rename = "case")]
    pub cases: Vec<PlanetCase>,
    #[serde(default)]
    pub scale: PlanetScales,
}

impl PlanetExperiment {
    /// Parses and validates the file's text, at the paper's scale and at the CI scale.
    pub fn parse(text: &str, file: &Path) -> Result<Self, ConfigError> {
        crate::validate::parse_validated(text, file)
    }

    /// Checks every value against its allowed range.
    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, true)?;
        self.disc.validate(c)?;
        let p = &self.planet;
        c.real(
            "planet.mass_jupiter",
            p.mass_jupiter,
            p.mass_jupiter > 0.0 && p.mass_jupiter < 100.0,
            "(0, 100)",
        )?;
        c.real(
            "planet.orbit_radius",
            p.orbit_radius,
            p.orbit_radius > self.disc.accretion_radius && p.orbit_radius <= 1e5,
            "(disc.accretion_radius, 1e5] au",
        )?;
        c.within("planet.softening_hill", p.softening_hill, 0.0, 2.0)?;
        c.within("planet.accretion_hill", p.accretion_hill, 0.0, 1.0)?;
        let ph = &self.physics;
        validate_gas(c, "physics", ph.temperature, ph.mean_molecular_weight)?;
        c.within("physics.beta", ph.beta, 0.0, 20.0)?;
        c.duration("physics.duration_years", ph.duration_years)?;
        self.numerics.validate(c, ph.duration_years)?;
        let o = &self.output;
        let dt = self.numerics.sample_interval_years;
        for (key, v) in [
            (
                "output.checkpoint_interval_years",
                o.checkpoint_interval_years,
            ),
            ("output.snapshot_interval_years", o.snapshot_interval_years),
        ] {
            c.multiple_of(key, v, dt, "numerics.sample_interval_years")?;
        }
        c.count("output.map_cells", o.map_cells, 16, 4096)?;
        c.positive_up_to("output.map_extent", o.map_extent, 1e5)?;
        c.count("output.profile_bins", o.profile_bins, 1, 100_000)?;
        // The maps must reach the disc and resolve its width, or they come out empty at the
        // end of the run; a wake circle outside the disc has no gas to compare (its
        // contrast would be 0/0).
        let d = &self.disc;
        c.real(
            "output.map_extent",
            o.map_extent,
            o.map_extent > d.inner_radius,
            &format!(
                "(disc.inner_radius = {} au, 1e5] au, to reach the disc",
                d.inner_radius
            ),
        )?;
        let widest = (d.outer_radius - d.inner_radius) / 4.0;
        c.real(
            "output.map_cells",
            o.map_cells as f64,
            2.0 * o.map_extent / o.map_cells as f64 <= widest,
            &format!(
                "at least {} for output.map_extent = {} au (cells no wider than a quarter of the disc's width, {widest} au)",
                (2.0 * o.map_extent / widest).ceil(),
                o.map_extent
            ),
        )?;
        // The gap is a few Hill radii wide (its troughs are sought within 5 R_H of the orbit,
        // the co-orbital gas within 2 R_H counted as gap): an annulus wider than R_H puts
        // the whole gap in one or two annuli, and its floor, troughs and widths mean nothing.
        let (_, hill) = self.planet_mass_and_hill_radius();
        let (r_min, r_max) = self.profile_range();
        let profile_span = r_max - r_min;
        let fewest = (profile_span / hill).ceil();
        c.real(
            "output.profile_bins",
            o.profile_bins as f64,
            o.profile_bins as f64 >= fewest,
            &format!(
                "at least {fewest} (annuli no wider than the planet's Hill radius, {hill:.3} au, over Σ(R)'s {profile_span} au)"
            ),
        )?;
        c.each(
            "output.wake_radii",
            &o.wake_radii,
            |r| r >= d.inner_radius && r <= d.outer_radius && r <= o.map_extent,
            &format!(
                "each in [disc.inner_radius, disc.outer_radius] = [{}, {}] au and ≤ output.map_extent",
                d.inner_radius, d.outer_radius
            ),
        )?;
        c.count("output.wake_radii (length)", o.wake_radii.len(), 0, 100)?;
        c.labels(self.cases.iter().map(|k| k.label.as_str()))?;
        for (k, case) in self.cases.iter().enumerate() {
            c.within(&format!("case[{k}].alpha"), case.alpha, 0.0, 10.0)?;
            c.switch(&format!("case[{k}].switch"), &case.switch)?;
        }
        if let Some(n) = self.scale.ci.particles {
            c.particles("scale.ci.particles", n)?;
        }
        if let Some(y) = self.scale.ci.duration_years {
            c.duration("scale.ci.duration_years", y)?;
        }
        Ok(())
    }

    /// The experiment at a scale.
    pub fn at_scale(&self, scale: Scale) -> Self {
        let mut e = self.clone();
        if scale == Scale::Ci {
            e.disc.particles = self.scale.ci.particles.unwrap_or(e.disc.particles);
            e.physics.duration_years = self
                .scale
                .ci
                .duration_years
                .unwrap_or(e.physics.duration_years);
        }
        e
    }

    /// Σ(R)'s radii (au): the disc's, each edge widened by a fifth of its width (the radii
    /// the gas spreads to), the inner one no lower than 0.
    pub fn profile_range(&self) -> (f64, f64) {
        let d = &self.disc;
        let pad = 0.2 * (d.outer_radius - d.inner_radius);
        ((d.inner_radius - pad).max(0.0), d.outer_radius + pad)
    }

    /// The Σ map's grid, `output.map_cells` squared over [−e, e]² au with e =
    /// `output.map_extent`, without values.
    pub fn map_grid(&self) -> diagnostics::map::Grid {
        let (e, cells) = (self.output.map_extent, self.output.map_cells);
        diagnostics::map::Grid {
            x: [-e, e],
            y: [-e, e],
            nx: cells,
            ny: cells,
            value: Vec::new(),
        }
    }

    /// Planet mass (M_sun) and Hill radius (au).
    pub fn planet_mass_and_hill_radius(&self) -> (f64, f64) {
        let m = self.planet.mass_jupiter * units::MJUP_MSUN;
        let hill = self.planet.orbit_radius * (m / (3.0 * self.disc.star_mass)).cbrt();
        (m, hill)
    }

    /// The star and the planet, the planet starting on the +x axis on the circular orbit of
    /// separation a, Ω = sqrt(G (M_* + M_p)/a³). `Circular`: the star fixed (the indirect
    /// term of the planet's pull on it is neglected), the planet's orbit prescribed.
    /// `Integrated`: both bodies, at −M_p/(M_*+M_p) a and +M_*/(M_*+M_p) a with the
    /// matching velocities Ω times those, so that the barycentre is at rest at the origin.
    pub fn point_masses(&self) -> Vec<PointMass> {
        let (m, hill) = self.planet_mass_and_hill_radius();
        let m_star = self.disc.star_mass;
        let a = self.planet.orbit_radius;
        let omega = (units::G * (m_star + m) / a.powi(3)).sqrt();
        let star = PointMass::star(m_star).with_accretion_radius(self.disc.accretion_radius);
        let planet = PointMass {
            mass: m,
            softening: self.planet.softening_hill * hill,
            motion: Motion::Circular {
                radius: a,
                angular_velocity: omega,
                phase: 0.0,
            },
            accretion_radius: self.planet.accretion_hill * hill,
        };
        match self.planet.motion {
            PlanetMotion::Circular => vec![star, planet],
            PlanetMotion::Integrated => {
                let body = |x: f64| Motion::Integrated {
                    position: [x, 0.0, 0.0],
                    velocity: [0.0, omega * x, 0.0],
                    feels_gas: true,
                };
                let total = m_star + m;
                vec![
                    PointMass {
                        motion: body(-m / total * a),
                        ..star
                    },
                    PointMass {
                        motion: body(m_star / total * a),
                        ..planet
                    },
                ]
            }
        }
    }

    /// The engine's configuration for one case (also used by `cargo xtask bench`).
    pub fn engine_config(&self, case: &PlanetCase) -> SimulationConfig {
        let p = &self.physics;
        self.numerics.engine_config(
            true,
            sph_core::eos::SoundSpeed::isothermal(p.temperature, p.mean_molecular_weight),
            case.alpha,
            p.beta,
            false,
        )
    }
}

impl crate::validate::Validate for PlanetExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}
