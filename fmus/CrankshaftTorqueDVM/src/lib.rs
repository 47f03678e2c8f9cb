//! The CrankshaftTorqueDVM FMU.
