//! Loading the vehicle's four table files into the chain's [`Tables`].
//!
//! The files are read here; parsing and validation (header, numbers, increasing axes, full
//! grid) are the library's [`crankcheck::table::csv`], whose errors name the file, line and column.

use super::error::InputError;
use super::input_file;
use super::vehicle::TablePaths;
use crankcheck::chain::Tables;
use crankcheck::table::csv::{CsvError, parse_converter, parse_loss_map, parse_residual};
use std::path::Path;

/// Reads and parses the four tables named in `vehicle.toml`.
pub fn load(paths: &TablePaths) -> Result<Tables, InputError> {
    Ok(Tables {
        gearbox_loss: parse_file(&paths.gearbox_loss, parse_loss_map)?,
        oil_pump_loss: parse_file(&paths.oil_pump_loss, parse_loss_map)?,
        converter: parse_file(&paths.converter, parse_converter)?,
        residual: parse_file(&paths.residual_loss, parse_residual)?,
    })
}

/// Reads `path` (a regular file, see [`input_file`]) and parses it with `parse` (the source
/// name in messages is the path).
pub fn parse_file<T>(
    path: &Path,
    parse: impl Fn(&str, &str) -> Result<T, CsvError>,
) -> Result<T, InputError> {
    let text = input_file::read_to_string(path)?;
    parse(&path.display().to_string(), &text).map_err(InputError::Table)
}
