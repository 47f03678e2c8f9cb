//! Parameter bindings: unit conversion, type checks, and setting them before initialization.

use crankcheck_fmi2_import::ImportError;
use crankcheck_fmi2_import::model_description::{ScalarVariable, Variability, VariableType};

use super::component::Comp;
use super::spec::{ComponentSpec, MasterError};
use crate::ssp::{Parameter, ParameterValue};

/// Converts a Real parameter value given in `unit` to the unit of `var`, using the FMU's
/// `UnitDefinitions`: a display unit of the variable's unit (`display = factor·value + offset`),
/// or two units with the same SI base-unit exponents (`SI = factor·value + offset`). A value for a
/// variable without a unit attribute is used as it is.
pub fn convert_to_variable_unit(
    md: &crankcheck_fmi2_import::ModelDescription,
    var: &ScalarVariable,
    value: f64,
    unit: &str,
) -> Result<f64, String> {
    let Some(target) = var.unit.as_deref() else {
        return Ok(value);
    };
    if target == unit {
        return Ok(value);
    }
    let find = |name: &str| md.unit_definitions.iter().find(|u| u.name == name);
    if let Some(display) =
        find(target).and_then(|u| u.display_units.iter().find(|d| d.name == unit))
    {
        return Ok((value - display.offset) / display.factor);
    }
    if let (Some(from), Some(to)) = (
        find(unit).and_then(|u| u.base_unit.as_ref()),
        find(target).and_then(|u| u.base_unit.as_ref()),
    ) && from.exponents == to.exponents
    {
        let si = from.factor * value + from.offset;
        return Ok((si - to.offset) / to.factor);
    }
    Err(format!(
        "variable \"{}\" is in {target}; the value {} is given in {unit}, which the FMU's UnitDefinitions do not convert to {target}",
        var.name,
        crate::num::short(value)
    ))
}

/// The value to set for a bound parameter, checked against the variable's type.
fn settable_value(var: &ScalarVariable, value: &ParameterValue) -> Result<SetValue, String> {
    let name = &var.name;
    match (var.kind, value) {
        (VariableType::Real, ParameterValue::Real(v)) => Ok(SetValue::Real(*v)),
        (VariableType::Real, ParameterValue::Integer(v)) => Ok(SetValue::Real(f64::from(*v))),
        (VariableType::Integer | VariableType::Enumeration, ParameterValue::Integer(v)) => {
            Ok(SetValue::Integer(*v))
        }
        (VariableType::Integer | VariableType::Enumeration, ParameterValue::Real(v))
            if v.fract() == 0.0 && v.abs() <= f64::from(i32::MAX) =>
        {
            Ok(SetValue::Integer(*v as i32))
        }
        (VariableType::Enumeration, ParameterValue::Enumeration(s)) => s
            .trim()
            .parse::<i32>()
            .map(SetValue::Integer)
            .map_err(|_| {
                format!("variable \"{name}\": enumeration literal \"{s}\" — give the literal's integer value")
            }),
        (VariableType::Boolean, ParameterValue::Boolean(b)) => Ok(SetValue::Boolean(*b)),
        (VariableType::String, ParameterValue::String(s)) => Ok(SetValue::String(s.clone())),
        (kind, value) => Err(format!(
            "variable \"{name}\" is {kind:?} but the bound value is {value:?}"
        )),
    }
}

/// A checked parameter value, ready for `fmi2Set*`.
enum SetValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// Sets every parameter binding of every component (`fmi2Set*`, in binding order, so a later
/// binding of a name wins); a Real given with a unit is converted to the variable's unit.
pub(super) fn set_parameters(
    components: &[ComponentSpec],
    comps: &mut [Comp],
) -> Result<(), MasterError> {
    for (spec, comp) in components.iter().zip(comps.iter_mut()) {
        for p in &spec.parameters {
            set_parameter(spec, comp, p)?;
        }
    }
    Ok(())
}

/// Checks, converts and sets one parameter binding.
fn set_parameter(spec: &ComponentSpec, comp: &mut Comp, p: &Parameter) -> Result<(), MasterError> {
    let init = MasterError::Initialization;
    let origin = p.origin.to_string();
    let var = comp.variable(&p.name, &origin)?.clone();
    let bad = |message: String| MasterError::Variable {
        origin: origin.clone(),
        message: format!("component \"{}\": {message}", spec.name),
    };
    if var.variability == Variability::Constant {
        return Err(MasterError::Variable {
            origin,
            message: format!(
                "variable \"{}\" of \"{}\" is a constant",
                var.name, spec.name
            ),
        });
    }
    let converted = match (&p.value, &p.unit) {
        (ParameterValue::Real(v), Some(unit)) => ParameterValue::Real(
            convert_to_variable_unit(comp.fmu.model_description(), &var, *v, unit).map_err(bad)?,
        ),
        (value, _) => value.clone(),
    };
    let value = settable_value(&var, &converted).map_err(bad)?;
    let vr = [var.value_reference];
    let inst = &mut comp.instance;
    match value {
        SetValue::Real(v) => inst.set_real(&vr, &[v]).map(|_| ()).map_err(init),
        SetValue::Integer(v) => inst.set_integer(&vr, &[v]).map(|_| ()).map_err(init),
        SetValue::Boolean(v) => inst.set_boolean(&vr, &[v]).map(|_| ()).map_err(init),
        SetValue::String(v) => match inst.set_string(&vr, &[v.as_str()]) {
            Ok(_) => Ok(()),
            Err(ImportError::Call(e)) => Err(init(e)),
            Err(source) => Err(MasterError::Import {
                component: spec.name.clone(),
                source,
            }),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_units_are_converted_with_the_fmus_unit_definitions() {
        let md = crankcheck_fmi2_import::ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <UnitDefinitions>
    <Unit name="K"><BaseUnit K="1"/><DisplayUnit name="degC" offset="-273.15"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
    <Unit name="deg/s"><BaseUnit s="-1" rad="1" factor="0.017453292519943295"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="oil" valueReference="0" causality="parameter" variability="fixed"><Real start="0" unit="K"/></ScalarVariable>
    <ScalarVariable name="w" valueReference="1" causality="parameter" variability="fixed"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="2" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#,
        )
        .unwrap();
        let oil = md.variable("oil").unwrap();
        let w = md.variable("w").unwrap();
        // 70 degC = 343.15 K (display = value − 273.15).
        assert_eq!(
            convert_to_variable_unit(&md, oil, 70.0, "degC").unwrap(),
            70.0 + 273.15
        );
        assert_eq!(
            convert_to_variable_unit(&md, oil, 300.0, "K").unwrap(),
            300.0
        );
        // 3000 rpm = 3000 / 9.549296585513721 rad/s = 100·π rad/s.
        let r = convert_to_variable_unit(&md, w, 3000.0, "rpm").unwrap();
        assert!((r - 100.0 * std::f64::consts::PI).abs() < 1e-12, "{r}");
        // 180 deg/s = π rad/s through the base units.
        let r = convert_to_variable_unit(&md, w, 180.0, "deg/s").unwrap();
        assert!((r - std::f64::consts::PI).abs() < 1e-15, "{r}");
        // No unit on the variable: the value is used as it is.
        assert_eq!(
            convert_to_variable_unit(&md, md.variable("g").unwrap(), 2.0, "N").unwrap(),
            2.0
        );
        // Incompatible or unknown units are refused with both names.
        let err = convert_to_variable_unit(&md, oil, 1.0, "rpm").unwrap_err();
        assert!(
            err.contains("\"oil\" is in K") && err.contains("rpm"),
            "{err}"
        );
    }
}
