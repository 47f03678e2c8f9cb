//! The command line's own inputs: the measurement log and `vehicle.toml`.

use std::io::Write as _;
use std::path::Path;

use crankcheck_cli::log::read_nominated;
use crankcheck_cli::vehicle::Vehicle;

use crate::fixtures::demo_vehicle;

/// The log reader with the demo vehicle's nomination, on the bytes written to a temporary
/// file (the reader takes a path). Every accepted log must hold as many samples in each
/// nominated column as it has time stamps.
pub fn log_csv(data: &[u8]) {
    let Ok(mut file) = tempfile::Builder::new().suffix(".csv").tempfile() else {
        return;
    };
    if file.write_all(data).and_then(|()| file.flush()).is_err() {
        return;
    }
    let vehicle = demo_vehicle();
    let Ok(log) = read_nominated(file.path(), vehicle) else {
        return;
    };
    for input in crankcheck_cli::vehicle::Input::ALL {
        assert_eq!(
            log.get(input).len(),
            log.len(),
            "{}: a column of another length than the time column",
            input.name()
        );
    }
}

/// `Vehicle::parse` on the bytes as text, as if read from `examples/vehicle/vehicle.toml`.
pub fn vehicle_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = Vehicle::parse(text, Path::new("fuzz/vehicle.toml"));
}
