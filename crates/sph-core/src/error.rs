//! Typed errors of the engine: invalid parameters and runs that went wrong.

use thiserror::Error;

/// Everything the engine can refuse or fail at.
#[derive(Debug, Error, PartialEq)]
pub enum SphError {
    /// A parameter is outside its allowed range.
    #[error("invalid parameter `{name}` = {value}: allowed range is {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: String,
        allowed: &'static str,
    },
    /// The smoothing-length iteration did not converge for a particle.
    #[error(
        "smoothing length of particle {particle} did not converge after {iterations} iterations (last h = {h:e})"
    )]
    SmoothingLengthNotConverged {
        particle: usize,
        iterations: usize,
        h: f64,
    },
    /// A particle's state became NaN or infinite.
    #[error(
        "non-finite {quantity} of particle {particle} at step {step} (t = {time:e} code units)"
    )]
    NonFinite {
        quantity: &'static str,
        particle: usize,
        step: u64,
        time: f64,
    },
    /// A particle asked for a time step smaller than the deepest block level allows.
    #[error(
        "particle {particle} needs dt = {dt:e} but the smallest step allowed is {dt_min:e} (dt_max / 2^level_cap: `level_cap` is 30 unless set, at most 52); raise `level_cap` or look at the particle: {state}"
    )]
    TimeStepTooSmall {
        particle: usize,
        dt: f64,
        dt_min: f64,
        /// The particle's state, for diagnosis (id, |r|, h, |v|, |a|, v_sig, neighbours).
        state: String,
    },
    /// An integrated point mass asked for a step smaller than the deepest level allows.
    #[error(
        "integrated point mass {body} needs dt = {dt:e} but the smallest step allowed is {dt_min:e} (dt_max / 2^level_cap: `level_cap` is 30 unless set, at most 52); raise `level_cap` or check its orbit (a close encounter?)"
    )]
    BodyTimeStepTooSmall { body: usize, dt: f64, dt_min: f64 },
    /// The run has gone on so long that its tick grid no longer counts exactly in f64.
    #[error(
        "block {blocks} would end at 2^53 ticks or beyond (the tick grid is {levels} levels deep): the clock is no longer exact; use a longer dt_max (sample interval) or fewer levels"
    )]
    ClockExhausted { blocks: u64, levels: u32 },
    /// A neighbour search radius reached half the periodic box.
    #[error(
        "a neighbour search of radius {radius:e} needs a periodic box wider than twice that; the narrowest side is {side:e} (use more particles across the box or fewer neighbours)"
    )]
    PeriodicBoxTooSmall { radius: f64, side: f64 },
}

/// Checks `value` lies in a range; returns [`SphError::InvalidParameter`] otherwise.
pub fn check_range(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), SphError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SphError::InvalidParameter {
            name,
            value: format!("{value}"),
            allowed,
        })
    }
}
