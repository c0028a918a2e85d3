//! The ring-spreading experiment (Sect. 6.1, Table 2): a Gaussian ring on Keplerian orbits,
//! evolved under the star's gravity and AV, and the fall of its peak surface density.
//!
//! By idea: [`experiment`] the experiment file, [`run`](mod@run) one case's evolution and the cache,
//! [`file`](mod@file) a file's cases run and written, [`cases`] the cases' records, [`table`] and
//! [`plots`] what is written.

pub mod cases;
pub mod experiment;
pub mod file;
pub mod plots;
pub mod run;
pub mod table;

pub use experiment::*;
pub use file::{RingOutcome, RingRun, repro_ring, run_record, run_ring_file};
pub use run::*;
pub use table::{
    alignment_time_series, ring_frame, ring_identity_columns, ring_time_series, table2_markdown,
};
