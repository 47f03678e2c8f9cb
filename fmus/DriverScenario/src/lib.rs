//! The DriverScenario FMU.
