//! The whole compensation chain: one sample, offline runs and the causal (online) form.
