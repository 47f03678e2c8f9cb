//! crankcheck-plant
