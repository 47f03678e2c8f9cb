//! A tolerant reader of FMI 2.0 `modelDescription.xml`.
//!
//! It reads what a co-simulation master needs — the `fmiModelDescription` attributes,
//! `CoSimulation`, `UnitDefinitions`, `DefaultExperiment`, `ModelVariables` and `ModelStructure` —
//! and ignores everything else: vendor annotations, `<Annotations>` inside variables, unknown
//! attributes and elements, any attribute order. A value it needs and cannot read is an error
//! naming the element, the attribute, the value and the line.

use std::collections::BTreeMap;

use crate::xml::{Element, XmlError, parse_document};

/// The parts of `modelDescription.xml` a co-simulation master uses.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion` (always starts with `2.`).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`, passed to `fmi2Instantiate`.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// The Co-Simulation interface, if the FMU has one.
    pub co_simulation: Option<CoSimulation>,
    /// `UnitDefinitions`.
    pub unit_definitions: Vec<Unit>,
    /// `DefaultExperiment`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `ModelVariables`, in document order (index 0 = ScalarVariable index 1).
    pub model_variables: Vec<ScalarVariable>,
    /// `ModelStructure`.
    pub model_structure: ModelStructure,
    by_name: BTreeMap<String, usize>,
}

/// `<CoSimulation>` attributes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    /// Base name of the shared library.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, FMI 2.0 spelling).
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
}

/// One `<Unit>` of `UnitDefinitions`.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// Unit name, e.g. `N.m`.
    pub name: String,
    /// SI base-unit exponents and conversion, if given.
    pub base_unit: Option<BaseUnit>,
    /// Display units.
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: `value_SI = factor · value + offset`, with SI exponents.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseUnit {
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    /// Factor.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
}

/// `<DisplayUnit>`: `display = factor · value + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    /// Display unit name, e.g. `rpm`.
    pub name: String,
    /// Factor.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime` in s.
    pub start_time: Option<f64>,
    /// `stopTime` in s.
    pub stop_time: Option<f64>,
    /// `tolerance`.
    pub tolerance: Option<f64>,
    /// `stepSize` in s.
    pub step_size: Option<f64>,
}

/// `causality` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local` (the default).
    Local,
    /// `independent`.
    Independent,
}

/// `variability` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`.
    Fixed,
    /// `tunable`.
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous` (the default).
    Continuous,
}

/// `initial` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// `exact`.
    Exact,
    /// `approx`.
    Approx,
    /// `calculated`.
    Calculated,
}

/// The type element of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VariableType {
    /// `<Real>`: accessed with `fmi2GetReal`/`fmi2SetReal`.
    Real,
    /// `<Integer>`.
    Integer,
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
    /// `<Enumeration>`: accessed as Integer.
    Enumeration,
}

/// A start value, typed like its variable (an Enumeration's is an `Integer`).
#[derive(Debug, Clone, PartialEq)]
pub enum StartValue {
    /// Real.
    Real(f64),
    /// Integer or Enumeration.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub value_reference: u32,
    /// `description`.
    pub description: Option<String>,
    /// `causality`.
    pub causality: Causality,
    /// `variability`.
    pub variability: Variability,
    /// `initial`, if given.
    pub initial: Option<Initial>,
    /// The type element.
    pub kind: VariableType,
    /// `start`, if given.
    pub start: Option<StartValue>,
    /// `unit` of a Real, if given.
    pub unit: Option<String>,
    /// `declaredType`, if given.
    pub declared_type: Option<String>,
    /// Line of the `<ScalarVariable>` start tag.
    pub line: usize,
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelStructure {
    /// `<Outputs>`.
    pub outputs: Vec<Unknown>,
    /// `<Derivatives>`.
    pub derivatives: Vec<Unknown>,
    /// `<InitialUnknowns>`.
    pub initial_unknowns: Vec<Unknown>,
}

/// One `<Unknown>` of the model structure.
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    /// 1-based index into `ModelVariables`.
    pub index: usize,
    /// 1-based indices it depends on; `None` = depends on all knowns (attribute absent).
    pub dependencies: Option<Vec<usize>>,
    /// `dependenciesKind`, one per dependency.
    pub dependencies_kind: Option<Vec<String>>,
}

impl ModelDescription {
    /// Parses the text of a `modelDescription.xml`.
    pub fn parse(text: &str) -> Result<Self, XmlError> {
        let root = parse_document(text)?;
        Self::from_element(&root)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.by_name.get(name).map(|&i| &self.model_variables[i])
    }

    /// Variables with causality `output`, in document order.
    pub fn outputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.model_variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    fn from_element(root: &Element) -> Result<Self, XmlError> {
        if root.name != "fmiModelDescription" {
            return Err(root.error(format!(
                "expected the root element <fmiModelDescription>, found <{}>",
                root.name
            )));
        }
        let fmi_version = root.required_attr("fmiVersion")?.trim().to_string();
        if !fmi_version.starts_with("2.") {
            return Err(root.error(format!(
                "fmiVersion: expected 2.0, found \"{fmi_version}\" (only FMI 2.0 is supported)"
            )));
        }
        let model_name = root.required_attr("modelName")?.to_string();
        let guid = root.required_attr("guid")?.to_string();

        let co_simulation = root
            .child("CoSimulation")
            .map(read_co_simulation)
            .transpose()?;
        let mut unit_definitions = Vec::new();
        if let Some(units) = root.child("UnitDefinitions") {
            for unit in units.children_named("Unit") {
                unit_definitions.push(read_unit(unit)?);
            }
        }
        let default_experiment = root
            .child("DefaultExperiment")
            .map(|e| {
                Ok::<_, XmlError>(DefaultExperiment {
                    start_time: e.parse_attr("startTime")?,
                    stop_time: e.parse_attr("stopTime")?,
                    tolerance: e.parse_attr("tolerance")?,
                    step_size: e.parse_attr("stepSize")?,
                })
            })
            .transpose()?;

        let variables_element = root
            .child("ModelVariables")
            .ok_or_else(|| root.error("<fmiModelDescription> lacks <ModelVariables>".into()))?;
        let mut model_variables = Vec::new();
        for sv in variables_element.children_named("ScalarVariable") {
            model_variables.push(read_variable(sv)?);
        }
        let mut by_name = BTreeMap::new();
        for (i, v) in model_variables.iter().enumerate() {
            if by_name.insert(v.name.clone(), i).is_some() {
                return Err(XmlError {
                    line: v.line,
                    message: format!("<ScalarVariable> name \"{}\" is used twice", v.name),
                });
            }
        }

        let model_structure = match root.child("ModelStructure") {
            Some(ms) => read_model_structure(ms, model_variables.len())?,
            None => ModelStructure::default(),
        };

        Ok(Self {
            fmi_version,
            model_name,
            guid,
            description: root.attr("description").map(str::to_string),
            generation_tool: root.attr("generationTool").map(str::to_string),
            co_simulation,
            unit_definitions,
            default_experiment,
            model_variables,
            model_structure,
            by_name,
        })
    }
}

fn flag(e: &Element, name: &str) -> Result<bool, XmlError> {
    Ok(e.bool_attr(name)?.unwrap_or(false))
}

fn read_co_simulation(e: &Element) -> Result<CoSimulation, XmlError> {
    let model_identifier = e.required_attr("modelIdentifier")?.trim().to_string();
    if model_identifier.is_empty()
        || model_identifier.contains(['/', '\\'])
        || model_identifier.starts_with('.')
    {
        return Err(e.error(format!(
            "<CoSimulation> modelIdentifier \"{model_identifier}\" is not a valid file name"
        )));
    }
    Ok(CoSimulation {
        model_identifier,
        needs_execution_tool: flag(e, "needsExecutionTool")?,
        can_handle_variable_communication_step_size: flag(
            e,
            "canHandleVariableCommunicationStepSize",
        )?,
        can_interpolate_inputs: flag(e, "canInterpolateInputs")?,
        max_output_derivative_order: e.parse_attr("maxOutputDerivativeOrder")?.unwrap_or(0),
        can_run_asynchronuously: flag(e, "canRunAsynchronuously")?,
        can_be_instantiated_only_once_per_process: flag(e, "canBeInstantiatedOnlyOncePerProcess")?,
        can_not_use_memory_management_functions: flag(e, "canNotUseMemoryManagementFunctions")?,
        can_get_and_set_fmu_state: flag(e, "canGetAndSetFMUstate")?,
        can_serialize_fmu_state: flag(e, "canSerializeFMUstate")?,
        provides_directional_derivative: flag(e, "providesDirectionalDerivative")?,
    })
}

fn read_unit(e: &Element) -> Result<Unit, XmlError> {
    let name = e.required_attr("name")?.to_string();
    let base_unit = e
        .child("BaseUnit")
        .map(|b| {
            let mut exponents = [0i32; 8];
            for (slot, key) in exponents
                .iter_mut()
                .zip(["kg", "m", "s", "A", "K", "mol", "cd", "rad"])
            {
                *slot = b.parse_attr(key)?.unwrap_or(0);
            }
            Ok::<_, XmlError>(BaseUnit {
                exponents,
                factor: b.parse_attr("factor")?.unwrap_or(1.0),
                offset: b.parse_attr("offset")?.unwrap_or(0.0),
            })
        })
        .transpose()?;
    let mut display_units = Vec::new();
    for d in e.children_named("DisplayUnit") {
        display_units.push(DisplayUnit {
            name: d.required_attr("name")?.to_string(),
            factor: d.parse_attr("factor")?.unwrap_or(1.0),
            offset: d.parse_attr("offset")?.unwrap_or(0.0),
        });
    }
    Ok(Unit {
        name,
        base_unit,
        display_units,
    })
}

fn read_variable(sv: &Element) -> Result<ScalarVariable, XmlError> {
    let name = sv.required_attr("name")?.to_string();
    let value_reference: u32 = sv.parse_attr("valueReference")?.ok_or_else(|| {
        sv.error(format!(
            "<ScalarVariable name=\"{name}\"> lacks the required attribute `valueReference`"
        ))
    })?;
    let causality = match sv.attr("causality").unwrap_or("local") {
        "parameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        "independent" => Causality::Independent,
        other => {
            return Err(sv.error(format!(
                "<ScalarVariable name=\"{name}\"> causality: expected parameter, calculatedParameter, input, output, local or independent, found \"{other}\""
            )));
        }
    };
    let variability = match sv.attr("variability").unwrap_or("continuous") {
        "constant" => Variability::Constant,
        "fixed" => Variability::Fixed,
        "tunable" => Variability::Tunable,
        "discrete" => Variability::Discrete,
        "continuous" => Variability::Continuous,
        other => {
            return Err(sv.error(format!(
                "<ScalarVariable name=\"{name}\"> variability: expected constant, fixed, tunable, discrete or continuous, found \"{other}\""
            )));
        }
    };
    let initial = match sv.attr("initial") {
        None => None,
        Some("exact") => Some(Initial::Exact),
        Some("approx") => Some(Initial::Approx),
        Some("calculated") => Some(Initial::Calculated),
        Some(other) => {
            return Err(sv.error(format!(
                "<ScalarVariable name=\"{name}\"> initial: expected exact, approx or calculated, found \"{other}\""
            )));
        }
    };
    let type_element = sv
        .children
        .iter()
        .find(|c| matches!(c.name.as_str(), "Real" | "Integer" | "Boolean" | "String" | "Enumeration"))
        .ok_or_else(|| {
            sv.error(format!(
                "<ScalarVariable name=\"{name}\"> has no type element (Real, Integer, Boolean, String or Enumeration)"
            ))
        })?;
    let in_variable = |e: XmlError| XmlError {
        line: e.line,
        message: format!("variable \"{name}\": {}", e.message),
    };
    let (kind, start) = match type_element.name.as_str() {
        "Real" => (
            VariableType::Real,
            type_element
                .parse_attr::<f64>("start")
                .map_err(in_variable)?
                .map(StartValue::Real),
        ),
        "Integer" => (
            VariableType::Integer,
            type_element
                .parse_attr::<i32>("start")
                .map_err(in_variable)?
                .map(StartValue::Integer),
        ),
        "Enumeration" => (
            VariableType::Enumeration,
            type_element
                .parse_attr::<i32>("start")
                .map_err(in_variable)?
                .map(StartValue::Integer),
        ),
        "Boolean" => (
            VariableType::Boolean,
            type_element
                .bool_attr("start")
                .map_err(in_variable)?
                .map(StartValue::Boolean),
        ),
        _ => (
            VariableType::String,
            type_element
                .attr("start")
                .map(|s| StartValue::String(s.to_string())),
        ),
    };
    Ok(ScalarVariable {
        value_reference,
        description: sv.attr("description").map(str::to_string),
        causality,
        variability,
        initial,
        kind,
        start,
        unit: type_element.attr("unit").map(str::to_string),
        declared_type: type_element.attr("declaredType").map(str::to_string),
        line: sv.line,
        name,
    })
}

fn index_list(e: &Element, attr: &str, count: usize) -> Result<Option<Vec<usize>>, XmlError> {
    let Some(text) = e.attr(attr) else {
        return Ok(None);
    };
    let mut out = Vec::new();
    for token in text.split_whitespace() {
        let index: usize = token.parse().map_err(|_| {
            e.error(format!(
                "<{}> {attr}: cannot read \"{token}\" as a variable index",
                e.name
            ))
        })?;
        if index == 0 || index > count {
            return Err(e.error(format!(
                "<{}> {attr}: index {index} is outside 1..={count} (the number of ScalarVariables)",
                e.name
            )));
        }
        out.push(index);
    }
    Ok(Some(out))
}

fn read_unknowns(list: Option<&Element>, count: usize) -> Result<Vec<Unknown>, XmlError> {
    let mut out = Vec::new();
    let Some(list) = list else {
        return Ok(out);
    };
    for u in list.children_named("Unknown") {
        let index: usize = u
            .parse_attr("index")?
            .ok_or_else(|| u.error("<Unknown> lacks the required attribute `index`".to_string()))?;
        if index == 0 || index > count {
            return Err(u.error(format!(
                "<Unknown> index {index} is outside 1..={count} (the number of ScalarVariables)"
            )));
        }
        let dependencies = index_list(u, "dependencies", count)?;
        let dependencies_kind = u
            .attr("dependenciesKind")
            .map(|s| s.split_whitespace().map(str::to_string).collect::<Vec<_>>());
        if let (Some(d), Some(k)) = (&dependencies, &dependencies_kind)
            && d.len() != k.len()
        {
            return Err(u.error(format!(
                "<Unknown index=\"{index}\"> has {} dependencies but {} dependenciesKind entries",
                d.len(),
                k.len()
            )));
        }
        out.push(Unknown {
            index,
            dependencies,
            dependencies_kind,
        });
    }
    Ok(out)
}

fn read_model_structure(ms: &Element, count: usize) -> Result<ModelStructure, XmlError> {
    Ok(ModelStructure {
        outputs: read_unknowns(ms.child("Outputs"), count)?,
        derivatives: read_unknowns(ms.child("Derivatives"), count)?,
        initial_unknowns: read_unknowns(ms.child("InitialUnknowns"), count)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOLERANT: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription guid="{abc}" vendorFlag="x" fmiVersion="2.0" modelName="M"
    generationTool="SomeTool 1.2" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"
      vendor:extra="1" canGetAndSetFMUstate="false">
    <SourceFiles><File name="m.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
  </UnitDefinitions>
  <VendorAnnotations>
    <Tool name="SomeTool"><anything deep="1"><nested/></anything></Tool>
  </VendorAnnotations>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01" unknownAttr="q"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real start="1.5" unit="rad/s"/>
      <Annotations><Tool name="SomeTool"><Data x="y"/></Tool></Annotations>
    </ScalarVariable>
    <ScalarVariable valueReference="1" name="y" causality="output" initial="calculated" tool:flag="1">
      <Annotations/>
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed">
      <Integer start="-3"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="0" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="s" valueReference="0" causality="parameter" variability="fixed">
      <String start="a &amp; b"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="2" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1" dependenciesKind="fixed"/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

    #[test]
    fn reads_a_model_description_with_vendor_content() {
        let md = ModelDescription::parse(TOLERANT).unwrap();
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(md.guid, "{abc}");
        assert_eq!(md.model_name, "M");
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(cs.model_identifier, "M");
        assert!(cs.can_handle_variable_communication_step_size);
        assert!(!cs.can_get_and_set_fmu_state);
        assert_eq!(md.unit_definitions[0].name, "rad/s");
        let bu = md.unit_definitions[0].base_unit.as_ref().unwrap();
        assert_eq!(bu.exponents, [0, 0, -1, 0, 0, 0, 0, 1]);
        assert_eq!(md.unit_definitions[0].display_units[0].name, "rpm");
        let de = md.default_experiment.unwrap();
        assert_eq!(
            (de.start_time, de.stop_time, de.step_size),
            (Some(0.0), Some(10.0), Some(0.01))
        );
        assert_eq!(md.model_variables.len(), 6);
        let u = md.variable("u").unwrap();
        assert_eq!(u.causality, Causality::Input);
        assert_eq!(u.start, Some(StartValue::Real(1.5)));
        assert_eq!(u.unit.as_deref(), Some("rad/s"));
        let y = md.variable("y").unwrap();
        assert_eq!((y.value_reference, y.kind), (1, VariableType::Real));
        assert_eq!(y.initial, Some(Initial::Calculated));
        assert_eq!(y.variability, Variability::Continuous);
        assert_eq!(
            md.variable("n").unwrap().start,
            Some(StartValue::Integer(-3))
        );
        assert_eq!(md.variable("b").unwrap().kind, VariableType::Boolean);
        assert_eq!(
            md.variable("s").unwrap().start,
            Some(StartValue::String("a & b".into()))
        );
        let e = md.variable("e").unwrap();
        assert_eq!(
            (e.kind, e.start.clone()),
            (VariableType::Enumeration, Some(StartValue::Integer(2)))
        );
        assert_eq!(
            md.outputs().map(|v| v.name.as_str()).collect::<Vec<_>>(),
            ["y", "b"]
        );
        let outs = &md.model_structure.outputs;
        assert_eq!(outs[0].dependencies, Some(vec![1]));
        assert_eq!(outs[1].dependencies, Some(vec![]));
        assert_eq!(md.model_structure.initial_unknowns[0].dependencies, None);
    }

    #[test]
    fn bad_start_value_names_variable_attribute_and_line() {
        let text = TOLERANT.replace("<Real start=\"1.5\"", "<Real start=\"fast\"");
        let err = ModelDescription::parse(&text).unwrap_err();
        assert_eq!(err.line, 17, "{err}"); // the <Real> element
        assert!(
            err.message.contains("\"u\"") && err.message.contains("fast"),
            "{err}"
        );
    }

    #[test]
    fn unknown_causality_and_out_of_range_index_are_refused() {
        let text = TOLERANT.replace("causality=\"input\"", "causality=\"sideways\"");
        let err = ModelDescription::parse(&text).unwrap_err();
        assert!(err.message.contains("sideways"), "{err}");
        assert_eq!(err.line, 16); // the <ScalarVariable name="u"> element
        let text = TOLERANT.replace("<Unknown index=\"4\"", "<Unknown index=\"9\"");
        let err = ModelDescription::parse(&text).unwrap_err();
        assert!(err.message.contains("index 9"), "{err}");
    }

    #[test]
    fn fmi_1_and_fmi_3_are_refused() {
        let text = TOLERANT.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"");
        let err = ModelDescription::parse(&text).unwrap_err();
        assert!(err.message.contains("3.0"), "{err}");
        assert_eq!(err.line, 2);
    }

    #[test]
    fn missing_value_reference_is_named() {
        let text = TOLERANT.replace("valueReference=\"1\" ", "");
        let err = ModelDescription::parse(&text).unwrap_err();
        assert!(
            err.message.contains("valueReference") && err.message.contains("\"y\""),
            "{err}"
        );
    }
}
