//! The co-simulation master: SSP system descriptions, stepping, CSV recording.
