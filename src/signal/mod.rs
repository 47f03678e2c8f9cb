//! Signal processing: Butterworth filters (fixed-rate and for any sequence of steps),
//! derivatives, spectrum, delay estimation.

pub mod delay;
pub mod derivative;
pub mod filter;
pub mod spectrum;
pub mod step_filter;
