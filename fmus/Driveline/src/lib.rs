//! The Driveline FMU.
