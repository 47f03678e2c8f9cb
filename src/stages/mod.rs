//! The stages of the compensation chain, one module each.
