//! Signal processing: Butterworth filters, derivatives, spectrum, delay estimation.

pub mod delay;
pub mod derivative;
pub mod filter;
pub mod spectrum;
