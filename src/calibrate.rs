//! Residual-loss calibration from a coasting log (stage 9).
