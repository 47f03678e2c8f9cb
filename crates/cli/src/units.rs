//! Units of logged signals and their conversion to the chain's SI units.
//!
//! A measurement log carries each signal in the unit its tool chose (engine speed in rpm, oil
//! temperature in °C, …); `vehicle.toml` names that unit beside the column, and every value is
//! converted to SI right after it is read:
//!
//! | unit   | quantity     | to SI                  |
//! |--------|--------------|------------------------|
//! | `rpm`  | speed        | `ω = n · 2π / 60` rad/s |
//! | `rad/s`| speed        | unchanged              |
//! | `degC` | temperature  | `T = θ + 273.15` K      |
//! | `K`    | temperature  | unchanged              |
//! | `N.m`  | torque       | unchanged              |
//! | `s`    | time         | unchanged              |
//! | `ms`   | time         | `t = t_ms / 1000` s     |
//! | `1`    | dimensionless (gear number, lock-up flag) | unchanged |

use std::fmt;

/// What a signal measures; each chain input expects one quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Time,
    Torque,
    Speed,
    Temperature,
    Dimensionless,
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::Time => "time",
            Quantity::Torque => "torque",
            Quantity::Speed => "angular speed",
            Quantity::Temperature => "temperature",
            Quantity::Dimensionless => "a plain number",
        })
    }
}

/// A unit a log column may be recorded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Rpm,
    RadPerS,
    DegC,
    Kelvin,
    NewtonMetre,
    Second,
    Millisecond,
    One,
}

impl Unit {
    /// Every accepted unit with its spelling in `vehicle.toml`.
    pub const ALL: [(Unit, &'static str); 8] = [
        (Unit::Rpm, "rpm"),
        (Unit::RadPerS, "rad/s"),
        (Unit::DegC, "degC"),
        (Unit::Kelvin, "K"),
        (Unit::NewtonMetre, "N.m"),
        (Unit::Second, "s"),
        (Unit::Millisecond, "ms"),
        (Unit::One, "1"),
    ];

    /// Parses the spelling used in `vehicle.toml` (exact, case-sensitive: `K` is not `k`).
    pub fn parse(text: &str) -> Option<Unit> {
        Unit::ALL
            .iter()
            .find(|(_, name)| *name == text)
            .map(|(unit, _)| *unit)
    }

    /// The spelling used in `vehicle.toml`.
    pub fn name(self) -> &'static str {
        Unit::ALL
            .iter()
            .find(|(unit, _)| *unit == self)
            .map(|(_, name)| *name)
            .unwrap_or("?")
    }

    /// The quantity this unit measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Unit::Rpm | Unit::RadPerS => Quantity::Speed,
            Unit::DegC | Unit::Kelvin => Quantity::Temperature,
            Unit::NewtonMetre => Quantity::Torque,
            Unit::Second | Unit::Millisecond => Quantity::Time,
            Unit::One => Quantity::Dimensionless,
        }
    }

    /// The units accepted for a quantity, for error messages.
    pub fn names_for(quantity: Quantity) -> Vec<&'static str> {
        Unit::ALL
            .iter()
            .filter(|(unit, _)| unit.quantity() == quantity)
            .map(|(_, name)| *name)
            .collect()
    }

    /// Converts a value in this unit to SI (rad/s, K, N·m, s).
    pub fn to_si(self, value: f64) -> f64 {
        match self {
            Unit::Rpm => value * std::f64::consts::PI / 30.0,
            Unit::DegC => value + 273.15,
            Unit::Millisecond => value / 1000.0,
            Unit::RadPerS | Unit::Kelvin | Unit::NewtonMetre | Unit::Second | Unit::One => value,
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// rad/s → rpm, for display.
pub fn rad_s_to_rpm(speed_rad_s: f64) -> f64 {
    speed_rad_s * 30.0 / std::f64::consts::PI
}

/// K → °C, for display.
pub fn k_to_degc(temperature_k: f64) -> f64 {
    temperature_k - 273.15
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpm_to_rad_s() {
        // 3000 rpm = 3000 · 2π / 60 = 100π rad/s = 314.159 265 358 979 rad/s.
        assert!((Unit::Rpm.to_si(3000.0) - 314.159_265_358_979_3).abs() < 1e-12);
        assert!((rad_s_to_rpm(314.159_265_358_979_3) - 3000.0).abs() < 1e-9);
    }

    #[test]
    fn degc_to_kelvin() {
        // 70 °C = 343.15 K.
        assert_eq!(Unit::DegC.to_si(70.0), 343.15);
        assert!((k_to_degc(343.15) - 70.0).abs() < 1e-12);
    }

    #[test]
    fn milliseconds() {
        assert_eq!(Unit::Millisecond.to_si(250.0), 0.25);
    }

    #[test]
    fn parse_round_trips_and_is_case_sensitive() {
        for (unit, name) in Unit::ALL {
            assert_eq!(Unit::parse(name), Some(unit));
            assert_eq!(unit.name(), name);
        }
        assert_eq!(Unit::parse("k"), None);
        assert_eq!(Unit::parse("Nm"), None);
    }

    #[test]
    fn quantities() {
        assert_eq!(Unit::names_for(Quantity::Speed), vec!["rpm", "rad/s"]);
        assert_eq!(Unit::names_for(Quantity::Temperature), vec!["degC", "K"]);
    }
}
