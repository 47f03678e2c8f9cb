//! The units a model's variables may use: each with its SI base-unit exponents and display
//! units, as modelDescription.xml's UnitDefinitions declare them. The description of a
//! model declares exactly the units its variables use ([`mod@crate::model_description`]).

/// Exponents of the SI base units (and `rad`) of a unit, in the order of FMI 2.0's
/// `BaseUnit` attributes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BaseUnit {
    pub kg: i8,
    pub m: i8,
    pub s: i8,
    pub a: i8,
    pub k: i8,
    pub mol: i8,
    pub cd: i8,
    pub rad: i8,
}

impl BaseUnit {
    /// `(attribute name, exponent)` of every non-zero exponent, in attribute order.
    pub fn exponents(&self) -> impl Iterator<Item = (&'static str, i8)> {
        [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("A", self.a),
            ("K", self.k),
            ("mol", self.mol),
            ("cd", self.cd),
            ("rad", self.rad),
        ]
        .into_iter()
        .filter(|(_, exponent)| *exponent != 0)
    }
}

/// A display unit: `display = factor · value + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A unit of UnitDefinitions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub base: BaseUnit,
    pub display_units: &'static [DisplayUnit],
}

const fn unit(name: &'static str, base: BaseUnit) -> Unit {
    Unit {
        name,
        base,
        display_units: &[],
    }
}

const NONE: BaseUnit = BaseUnit {
    kg: 0,
    m: 0,
    s: 0,
    a: 0,
    k: 0,
    mol: 0,
    cd: 0,
    rad: 0,
};

/// Revolutions per minute per rad/s: 60 / (2π).
pub const RPM_PER_RAD_S: f64 = 9.549296585513721;

/// Every unit known to the layer, sorted by name. Add a unit here to use it in a table.
pub const UNITS: &[Unit] = &[
    unit("1", NONE),
    unit("Hz", BaseUnit { s: -1, ..NONE }),
    unit(
        "J",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            ..NONE
        },
    ),
    unit(
        "J/K",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            k: -1,
            ..NONE
        },
    ),
    Unit {
        name: "K",
        base: BaseUnit { k: 1, ..NONE },
        display_units: &[DisplayUnit {
            name: "degC",
            factor: 1.0,
            offset: -273.15,
        }],
    },
    unit(
        "N.m",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            ..NONE
        },
    ),
    unit(
        "N.m.s/rad",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -1,
            rad: -1,
            ..NONE
        },
    ),
    unit(
        "N.m/K",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            k: -1,
            ..NONE
        },
    ),
    unit(
        "N.m/rad",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            rad: -1,
            ..NONE
        },
    ),
    unit(
        "W/K",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            k: -1,
            ..NONE
        },
    ),
    unit("kg", BaseUnit { kg: 1, ..NONE }),
    unit(
        "kg.m2",
        BaseUnit {
            kg: 1,
            m: 2,
            ..NONE
        },
    ),
    unit(
        "kg/m3",
        BaseUnit {
            kg: 1,
            m: -3,
            ..NONE
        },
    ),
    unit("m", BaseUnit { m: 1, ..NONE }),
    Unit {
        name: "m/s",
        base: BaseUnit {
            m: 1,
            s: -1,
            ..NONE
        },
        display_units: &[DisplayUnit {
            name: "km/h",
            factor: 3.6,
            offset: 0.0,
        }],
    },
    unit("m2", BaseUnit { m: 2, ..NONE }),
    Unit {
        name: "rad/s",
        base: BaseUnit {
            s: -1,
            rad: 1,
            ..NONE
        },
        display_units: &[DisplayUnit {
            name: "rpm",
            factor: RPM_PER_RAD_S,
            offset: 0.0,
        }],
    },
    unit(
        "rad/s2",
        BaseUnit {
            s: -2,
            rad: 1,
            ..NONE
        },
    ),
    unit("s", BaseUnit { s: 1, ..NONE }),
];

/// The unit called `name`, if the layer knows it.
pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|unit| unit.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_are_sorted_and_unique() {
        for pair in UNITS.windows(2) {
            assert!(
                pair[0].name < pair[1].name,
                "{} / {}",
                pair[0].name,
                pair[1].name
            );
        }
    }

    #[test]
    fn rpm_factor_is_60_over_two_pi() {
        assert_eq!(RPM_PER_RAD_S, 60.0 / (2.0 * std::f64::consts::PI));
        // 1200 rpm = 125.66370614359172 rad/s (the EngineEcm start speed).
        assert!((125.663_706_143_591_72 * RPM_PER_RAD_S - 1200.0).abs() < 1e-9);
    }

    #[test]
    fn a_torque_is_kg_m2_per_s2() {
        let exponents: Vec<_> = find("N.m").unwrap().base.exponents().collect();
        assert_eq!(exponents, [("kg", 1), ("m", 2), ("s", -2)]);
        assert!(find("N").is_none());
    }
}
