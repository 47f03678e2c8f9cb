//! crankcheck-fmi2-import
