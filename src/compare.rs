//! Comparison, gating, plateaus and per-plateau statistics (stage 11).
