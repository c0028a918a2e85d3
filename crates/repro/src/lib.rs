//! `repro`: experiment files in, tables and figures out.
//!
//! An experiment file in `experiments/` is declarative TOML: the physics, the numerics and
//! one `[[case]]` per row of a table of Cartwright & Stamatellos (2010). [`config`] reads and
//! validates it, an experiment kind ([`ring_spreading`], [`switch_values`] (and its `map`),
//! [`alignments`], [`periodicity`], [`planet_disc`], [`keplerian_ring`], [`cross_code`],
//! [`ring_calibration`]) runs its cases on the
//! `sph-core` engine, and [`report`] and [`plots`] write the DataFrame, the markdown table
//! with the paper's values beside ours ([`paper`]), and the figures.

pub mod alignments;
pub mod analyse;
pub mod config;
pub mod cross_code;
pub mod ensemble;
pub mod ic;
pub mod keplerian_ring;
pub mod kinds;
pub mod merge;
pub mod paper;
pub mod periodicity;
pub mod planet_disc;
pub mod plots;
pub mod readers;
pub mod report;
pub mod resolution;
pub mod ring_calibration;
pub mod ring_spreading;
pub mod rng;
pub mod runner;
pub mod snapshot;

pub use config::{ConfigError, Scale};
pub mod switch_values;
pub mod validate;
