//! crankcheck-fmi2-export
