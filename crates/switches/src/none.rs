//! No switch: the multiplier is 1 and AV, both its terms at full strength, acts on every
//! approaching pair.

pub use sph_core::switch::NoSwitch;
