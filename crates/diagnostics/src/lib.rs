//! Diagnostics of disc simulations. Every function here is a pure function of a particle
//! snapshot (positions, velocities, masses): no engine state, no I/O.
//!
//! - [`profile`]: surface-density profiles Σ(R) in radial bins;
//! - [`ring`]: the ring-spreading measures (Σ_max, δΣ, its least-squares trend, the radial
//!   variance and the effective viscosity it implies);
//! - [`gap`]: a planet's gap in Σ/Σ₀ (trough minima, widths) and Kanagawa et al.'s depth;
//! - [`courant`]: each particle's Courant step split into the sound and the approach part;
//! - [`wake`]: a planet's linear wake azimuth (Rafikov 2002) and Σ's contrast along it;
//! - [`dissipation`]: the viscous dissipation split by the term of Π_ij it comes from;
//! - [`alignment`]: prograde and retrograde linear alignments of close neighbours (δA±);
//! - [`map`]: SPH interpolation of Σ onto a grid or points;
//! - [`periodogram`]: the dominant period of an unevenly sampled series (Lomb-Scargle);
//! - [`stats`]: summary statistics of a per-particle quantity (switch values).

pub mod alignment;
pub mod courant;
pub mod dissipation;
pub mod gap;
pub mod map;
pub mod periodogram;
pub mod profile;
pub mod ring;
pub mod stats;
pub mod wake;
