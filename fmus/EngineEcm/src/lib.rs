//! The EngineEcm FMU.
