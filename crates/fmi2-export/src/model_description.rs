//! Writes a model's modelDescription.xml from its variable table ([`Model::variables`]) and
//! its metadata ([`ModelInfo`]), so the interface has one source: `cargo xtask gen
//! model-descriptions` writes `modelDescription/<modelIdentifier>.xml` with
//! [`model_description`], and each FMU crate tests that the committed file is what it writes.
//!
//! What the layer implements is fixed here (Co-Simulation only, FMU states that can be
//! serialized, no directional derivatives, no input interpolation, the log categories of
//! [`LOG_CATEGORIES`]); the rest comes from the table: the variables in order, the units they
//! use (defined by [`crate::units`], sorted by name), ModelStructure/Outputs with each
//! output's declared [`Variable::dependencies`], and InitialUnknowns (the outputs whose
//! `initial` is approx or calculated, and the calculated parameters).
//!
//! The table is checked first: unique names, a description for every variable, known units
//! and display units, start values where FMI 2.0 requires them (finite ones), discrete
//! non-Real variables, dependencies on inputs only. An error names the variable.

use crate::model::{
    Causality, Initial, LOG_CATEGORIES, LOG_CATEGORY_DESCRIPTIONS, Model, Start, VarType,
    Variability, Variable,
};
use crate::units::{self, Unit};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// The metadata of a model that is not in its variable table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelInfo {
    /// `description` of the model.
    pub description: &'static str,
    /// `author`.
    pub author: &'static str,
    /// `version` (the FMU crate's version).
    pub version: &'static str,
    /// `DefaultExperiment`.
    pub default_experiment: DefaultExperiment,
    /// `canHandleVariableCommunicationStepSize` of the CoSimulation element.
    pub can_handle_variable_communication_step_size: bool,
}

/// The `DefaultExperiment` element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time_s: f64,
    pub stop_time_s: f64,
    pub step_size_s: f64,
}

/// A variable table or metadata that cannot be written as a valid modelDescription.xml.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("modelDescription of {model}: {message}")]
pub struct DescriptionError {
    pub model: String,
    pub message: String,
}

/// The modelDescription.xml of a model type.
pub fn model_description<M: Model>(info: &ModelInfo) -> Result<String, DescriptionError> {
    write(M::MODEL_IDENTIFIER, M::GUID, info, &M::variables())
}

/// The modelDescription.xml of the model `identifier` (its `modelName` and `modelIdentifier`)
/// with `guid`, `info` and the variable table `variables`.
pub fn write(
    identifier: &str,
    guid: &str,
    info: &ModelInfo,
    variables: &[Variable],
) -> Result<String, DescriptionError> {
    let error = |message: String| DescriptionError {
        model: identifier.to_owned(),
        message,
    };
    let units = used_units(variables).map_err(error)?;
    check_table(variables).map_err(error)?;
    check_info(info).map_err(error)?;
    let mut xml = String::with_capacity(512 + 400 * variables.len());
    root(&mut xml, identifier, guid, info);
    co_simulation(&mut xml, identifier, info);
    unit_definitions(&mut xml, &units);
    log_categories(&mut xml);
    let e = &info.default_experiment;
    let _ = writeln!(
        xml,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        e.start_time_s, e.stop_time_s, e.step_size_s
    );
    model_variables(&mut xml, variables);
    model_structure(&mut xml, variables);
    xml.push_str("</fmiModelDescription>\n");
    Ok(xml)
}

/// The command that writes every committed modelDescription.xml.
pub const REGENERATE: &str = "cargo xtask gen model-descriptions";

/// The environment variable that makes [`compare_with_file`] write the file instead of comparing
/// it, when set to `1`. [`REGENERATE`] sets it and runs each FMU crate's test, so the tool that
/// writes the files never links two FMU crates (each exports the same `fmi2*` C symbols).
pub const WRITE_ENV: &str = "CRANKCHECK_WRITE_MODEL_DESCRIPTION";

/// Compares the committed `path` with what [`model_description`] writes for `M`: `Err` names
/// the file, the first line that differs (committed and written) and the command that
/// regenerates the file. An FMU crate calls it in a test. With [`WRITE_ENV`]` = 1` it writes
/// `path` instead (only when its text changes).
pub fn compare_with_file<M: Model>(info: &ModelInfo, path: &std::path::Path) -> Result<(), String> {
    let written = model_description::<M>(info).map_err(|e| e.to_string())?;
    if std::env::var_os(WRITE_ENV).is_some_and(|value| value == "1") {
        if std::fs::read_to_string(path).ok().as_deref() == Some(written.as_str()) {
            return Ok(());
        }
        return std::fs::write(path, &written)
            .map_err(|e| format!("writing {}: {e}", path.display()));
    }
    let committed = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: {e} (write it with `{REGENERATE}`)", path.display()))?;
    compare_text(&path.display().to_string(), &committed, &written)
}

/// `Ok` if `committed` (the file `name`) is `written`, else the first line that differs.
fn compare_text(name: &str, committed: &str, written: &str) -> Result<(), String> {
    if committed == written {
        return Ok(());
    }
    let mut written_lines = written.lines();
    let mut line = 1;
    for committed_line in committed.lines() {
        match written_lines.next() {
            Some(expected) if expected == committed_line => line += 1,
            expected => {
                return Err(format!(
                    "{name} is not what its variable table gives: line {line} is \
                     {committed_line:?}, expected {:?}; run `{REGENERATE}`",
                    expected.unwrap_or("(end of file)")
                ));
            }
        }
    }
    Err(match written_lines.next() {
        Some(expected) => format!(
            "{name} is not what its variable table gives: it ends before line {line}, \
             expected {expected:?}; run `{REGENERATE}`"
        ),
        None => format!(
            "{name} differs from what its variable table gives in its line ends; run `{REGENERATE}`"
        ),
    })
}

/// `text` with the characters XML attribute values cannot hold escaped.
pub fn escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\n' => escaped.push_str("&#10;"),
            '\r' => escaped.push_str("&#13;"),
            '\t' => escaped.push_str("&#9;"),
            other => escaped.push(other),
        }
    }
    escaped
}

/// The units the variables use, sorted by name; an unknown unit or a display unit the unit
/// does not have is an error naming the variable.
fn used_units(variables: &[Variable]) -> Result<Vec<&'static Unit>, String> {
    let mut used = BTreeMap::new();
    for variable in variables {
        let name = &variable.name;
        let Some(unit_name) = &variable.unit else {
            if let Some(display) = &variable.display_unit {
                return Err(format!(
                    "variable \"{name}\": displayUnit \"{display}\" without a unit"
                ));
            }
            continue;
        };
        let unit = units::find(unit_name).ok_or_else(|| {
            format!(
                "variable \"{name}\": unit \"{unit_name}\" is not in crankcheck_fmi2_export::units::UNITS (known: {})",
                units::UNITS.iter().map(|u| u.name).collect::<Vec<_>>().join(", ")
            )
        })?;
        if let Some(display) = &variable.display_unit
            && !unit.display_units.iter().any(|d| d.name == display)
        {
            return Err(format!(
                "variable \"{name}\": unit \"{unit_name}\" has no display unit \"{display}\" (it has: {})",
                unit.display_units
                    .iter()
                    .map(|d| d.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        used.insert(unit.name, unit);
    }
    Ok(used.into_values().collect())
}

/// Checks what FMI 2.0 requires of the table (see the module documentation).
fn check_table(variables: &[Variable]) -> Result<(), String> {
    let mut names = BTreeSet::new();
    for variable in variables {
        let name = &variable.name;
        if !names.insert(name.as_str()) {
            return Err(format!("variable \"{name}\" is declared twice"));
        }
        if variable.description.trim().is_empty() {
            return Err(format!("variable \"{name}\" has no description"));
        }
        if variable.ty != VarType::Real && variable.variability == Variability::Continuous {
            return Err(format!(
                "variable \"{name}\": a {} variable cannot be continuous (expected discrete, fixed, tunable or constant)",
                variable.ty.xml_name()
            ));
        }
        let needs_start = variable.causality == Causality::Input
            || matches!(
                variable.effective_initial(),
                Some(Initial::Exact | Initial::Approx)
            );
        match (&variable.start, needs_start) {
            (None, true) => {
                return Err(format!(
                    "variable \"{name}\" (causality {}) needs a start value",
                    variable.causality.xml_name()
                ));
            }
            (Some(Start::Real(value)), _) if !value.is_finite() => {
                return Err(format!(
                    "variable \"{name}\": start value must be finite, was {value}"
                ));
            }
            _ => {}
        }
        check_dependencies(variable, variables)?;
    }
    Ok(())
}

/// Dependencies are declared of outputs only, and name inputs of the table.
fn check_dependencies(variable: &Variable, variables: &[Variable]) -> Result<(), String> {
    let Some(dependencies) = &variable.dependencies else {
        return Ok(());
    };
    let name = &variable.name;
    if variable.causality != Causality::Output {
        return Err(format!(
            "variable \"{name}\": dependencies are declared of outputs only, it is {}",
            variable.causality.xml_name()
        ));
    }
    for vr in dependencies {
        if !variables
            .iter()
            .any(|v| v.value_reference == *vr && v.causality == Causality::Input)
        {
            return Err(format!(
                "output \"{name}\" depends on value reference {vr}, which is not an input"
            ));
        }
    }
    Ok(())
}

fn check_info(info: &ModelInfo) -> Result<(), String> {
    let e = &info.default_experiment;
    let finite = e.start_time_s.is_finite() && e.stop_time_s.is_finite();
    if !(finite && e.stop_time_s > e.start_time_s && e.step_size_s > 0.0) {
        return Err(format!(
            "DefaultExperiment: expected startTime < stopTime and stepSize > 0, got \
             startTime {}, stopTime {}, stepSize {}",
            e.start_time_s, e.stop_time_s, e.step_size_s
        ));
    }
    if info.description.trim().is_empty() || info.author.is_empty() || info.version.is_empty() {
        return Err("the model's description, author and version must not be empty".to_owned());
    }
    Ok(())
}

fn root(xml: &mut String, identifier: &str, guid: &str, info: &ModelInfo) {
    xml.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription\n");
    for (name, value) in [
        ("fmiVersion", "2.0"),
        ("modelName", identifier),
        ("guid", guid),
        ("description", info.description),
        ("author", info.author),
        ("version", info.version),
        ("generationTool", "crankcheck"),
        ("variableNamingConvention", "structured"),
    ] {
        let _ = writeln!(xml, "  {name}=\"{}\"", escape(value));
    }
    xml.push_str("  numberOfEventIndicators=\"0\">\n");
}

fn co_simulation(xml: &mut String, identifier: &str, info: &ModelInfo) {
    let _ = write!(
        xml,
        "  <CoSimulation\n    modelIdentifier=\"{}\"",
        escape(identifier)
    );
    let variable_step = if info.can_handle_variable_communication_step_size {
        "true"
    } else {
        "false"
    };
    for (name, value) in [
        ("needsExecutionTool", "false"),
        ("canHandleVariableCommunicationStepSize", variable_step),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("providesDirectionalDerivative", "false"),
    ] {
        let _ = write!(xml, "\n    {name}=\"{value}\"");
    }
    xml.push_str("/>\n");
}

fn unit_definitions(xml: &mut String, units: &[&Unit]) {
    if units.is_empty() {
        return;
    }
    xml.push_str("  <UnitDefinitions>\n");
    for unit in units {
        let name = escape(unit.name);
        let exponents: Vec<_> = unit.base.exponents().collect();
        if exponents.is_empty() && unit.display_units.is_empty() {
            let _ = writeln!(xml, "    <Unit name=\"{name}\"/>");
            continue;
        }
        let _ = writeln!(xml, "    <Unit name=\"{name}\">");
        if !exponents.is_empty() {
            xml.push_str("      <BaseUnit");
            for (attribute, exponent) in exponents {
                let _ = write!(xml, " {attribute}=\"{exponent}\"");
            }
            xml.push_str("/>\n");
        }
        for display in unit.display_units {
            let _ = write!(xml, "      <DisplayUnit name=\"{}\"", escape(display.name));
            if display.factor != 1.0 {
                let _ = write!(xml, " factor=\"{}\"", display.factor);
            }
            if display.offset != 0.0 {
                let _ = write!(xml, " offset=\"{}\"", display.offset);
            }
            xml.push_str("/>\n");
        }
        xml.push_str("    </Unit>\n");
    }
    xml.push_str("  </UnitDefinitions>\n");
}

fn log_categories(xml: &mut String) {
    xml.push_str("  <LogCategories>\n");
    for (name, description) in LOG_CATEGORIES.iter().zip(LOG_CATEGORY_DESCRIPTIONS) {
        let _ = writeln!(
            xml,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            escape(description)
        );
    }
    xml.push_str("  </LogCategories>\n");
}

/// A start value as modelDescription.xml writes it (Reals in Rust's shortest round-trip
/// form, which reads back to the same bits).
fn start_text(start: &Start) -> String {
    match start {
        Start::Real(value) => format!("{value}"),
        Start::Integer(value) => format!("{value}"),
        Start::Boolean(value) => format!("{value}"),
        Start::String(value) => escape(value),
    }
}

fn model_variables(xml: &mut String, variables: &[Variable]) {
    xml.push_str("  <ModelVariables>\n");
    for (index, variable) in variables.iter().enumerate() {
        let _ = write!(
            xml,
            "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\"",
            index + 1,
            escape(&variable.name),
            variable.value_reference,
            variable.causality.xml_name()
        );
        if variable.variability != Variability::Continuous {
            let _ = write!(xml, " variability=\"{}\"", variable.variability.xml_name());
        }
        if let Some(initial) = variable.initial {
            let _ = write!(xml, " initial=\"{}\"", initial.xml_name());
        }
        let _ = write!(
            xml,
            " description=\"{}\">\n      <{}",
            escape(&variable.description),
            variable.ty.xml_name()
        );
        if let Some(start) = &variable.start {
            let _ = write!(xml, " start=\"{}\"", start_text(start));
        }
        if let Some(unit) = &variable.unit {
            let _ = write!(xml, " unit=\"{}\"", escape(unit));
        }
        if let Some(display) = &variable.display_unit {
            let _ = write!(xml, " displayUnit=\"{}\"", escape(display));
        }
        xml.push_str("/>\n    </ScalarVariable>\n");
    }
    xml.push_str("  </ModelVariables>\n");
}

fn model_structure(xml: &mut String, variables: &[Variable]) {
    let index_of = |vr: u32| {
        variables
            .iter()
            .position(|v| v.value_reference == vr && v.causality == Causality::Input)
            .map_or(0, |i| i + 1)
    };
    let outputs: Vec<(usize, &Variable)> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| (i + 1, v))
        .collect();
    let initial_unknowns: Vec<usize> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            let calculated = matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            );
            (v.causality == Causality::Output && calculated)
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i + 1)
        .collect();
    if outputs.is_empty() && initial_unknowns.is_empty() {
        xml.push_str("  <ModelStructure/>\n");
        return;
    }
    xml.push_str("  <ModelStructure>\n");
    if !outputs.is_empty() {
        xml.push_str("    <Outputs>\n");
        for (index, output) in &outputs {
            let _ = write!(xml, "      <Unknown index=\"{index}\"");
            if let Some(dependencies) = &output.dependencies {
                let indices: BTreeSet<usize> =
                    dependencies.iter().map(|vr| index_of(*vr)).collect();
                let indices: Vec<String> = indices.iter().map(usize::to_string).collect();
                let _ = write!(xml, " dependencies=\"{}\"", indices.join(" "));
            }
            xml.push_str("/>\n");
        }
        xml.push_str("    </Outputs>\n");
    }
    if !initial_unknowns.is_empty() {
        xml.push_str("    <InitialUnknowns>\n");
        for index in initial_unknowns {
            let _ = writeln!(xml, "      <Unknown index=\"{index}\"/>");
        }
        xml.push_str("    </InitialUnknowns>\n");
    }
    xml.push_str("  </ModelStructure>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::xml_check::check_against;

    const INFO: ModelInfo = ModelInfo {
        description: "A test model: y = k·u",
        author: "crankcheck",
        version: "1.2.3",
        default_experiment: DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 2.5,
            step_size_s: 0.01,
        },
        can_handle_variable_communication_step_size: true,
    };

    /// One variable of every kind the writer handles.
    fn table() -> Vec<Variable> {
        vec![
            Variable::real_input("speed", 1, 125.5, Some("rad/s"), "Shaft speed")
                .with_display_unit(Some("rpm")),
            Variable::new(
                "gear",
                2,
                VarType::Integer,
                Causality::Input,
                Variability::Discrete,
                "Gear",
            )
            .with_start(Start::Integer(3)),
            Variable::real_output("torque", 10, Some("N.m"), "Torque (<= 0: drag)")
                .with_dependencies(&[2, 1]),
            Variable::new(
                "valid",
                11,
                VarType::Boolean,
                Causality::Output,
                Variability::Discrete,
                "Valid & \"checked\"",
            )
            .with_dependencies(&[]),
            Variable::real_output("temperature", 12, Some("K"), "Oil temperature")
                .with_display_unit(Some("degC")),
            Variable::real_parameter("k", 20, -0.25, Some("1"), "Gain"),
            Variable::string_parameter("table", 21, "a&b.csv", "Table file"),
            Variable::boolean_parameter("on", 22, true, "Switch"),
        ]
    }

    fn written() -> String {
        write("T", "{guid-1}", &INFO, &table()).unwrap()
    }

    #[test]
    fn an_independent_xml_reader_finds_the_table_in_what_is_written() {
        let xml = written();
        assert_eq!(
            check_against(&xml, "T", "{guid-1}", &table()),
            Vec::<String>::new()
        );
    }

    #[test]
    fn units_are_the_used_ones_sorted_with_their_base_and_display_units() {
        let xml = written();
        let expected = r#"  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" offset="-273.15"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
  </UnitDefinitions>
"#;
        assert!(xml.contains(expected), "{xml}");
    }

    #[test]
    fn model_structure_lists_outputs_with_sorted_dependency_indices() {
        let xml = written();
        let expected = r#"  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1 2"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;
        assert!(xml.ends_with(expected), "{xml}");
    }

    #[test]
    fn variables_attributes_and_metadata_are_written_escaped() {
        let xml = written();
        for line in [
            "  description=\"A test model: y = k·u\"",
            "  version=\"1.2.3\"",
            "  <DefaultExperiment startTime=\"0\" stopTime=\"2.5\" stepSize=\"0.01\"/>",
            "    <ScalarVariable name=\"torque\" valueReference=\"10\" causality=\"output\" \
             description=\"Torque (&lt;= 0: drag)\">",
            "    <ScalarVariable name=\"valid\" valueReference=\"11\" causality=\"output\" \
             variability=\"discrete\" description=\"Valid &amp; &quot;checked&quot;\">",
            "      <Real start=\"125.5\" unit=\"rad/s\" displayUnit=\"rpm\"/>",
            "      <Real start=\"-0.25\" unit=\"1\"/>",
            "      <String start=\"a&amp;b.csv\"/>",
            "      <Boolean start=\"true\"/>",
            "    canHandleVariableCommunicationStepSize=\"true\"",
        ] {
            assert!(xml.lines().any(|l| l == line), "missing {line:?} in\n{xml}");
        }
        let fixed_steps = ModelInfo {
            can_handle_variable_communication_step_size: false,
            ..INFO
        };
        let xml = write("T", "{guid-1}", &fixed_steps, &table()).unwrap();
        assert!(xml.contains("canHandleVariableCommunicationStepSize=\"false\""));
    }

    #[test]
    fn writing_is_deterministic() {
        assert_eq!(written(), written());
    }

    /// The error of writing `table()` changed by `edit`.
    fn error_of(edit: impl FnOnce(&mut Vec<Variable>)) -> String {
        let mut variables = table();
        edit(&mut variables);
        match write("T", "{guid-1}", &INFO, &variables) {
            Ok(_) => panic!("the edited table was written"),
            Err(error) => error.to_string(),
        }
    }

    #[test]
    fn a_bad_table_is_refused_naming_the_variable() {
        type Edit = fn(&mut Vec<Variable>);
        let cases: [(&str, Edit); 9] = [
            ("variable \"speed\": unit \"rpm\" is not in", |t| {
                t[0].unit = Some("rpm".into())
            }),
            (
                "variable \"speed\": unit \"rad/s\" has no display unit \"degC\" (it has: rpm)",
                |t| t[0].display_unit = Some("degC".into()),
            ),
            ("variable \"k\": displayUnit \"rpm\" without a unit", |t| {
                t[5].unit = None;
                t[5].display_unit = Some("rpm".into());
            }),
            ("variable \"gear\" is declared twice", |t| {
                t[0].name = "gear".into()
            }),
            ("variable \"k\" has no description", |t| {
                t[5].description = " ".into()
            }),
            (
                "variable \"gear\": a Integer variable cannot be continuous",
                |t| t[1].variability = Variability::Continuous,
            ),
            (
                "variable \"speed\" (causality input) needs a start value",
                |t| t[0].start = None,
            ),
            ("variable \"k\": start value must be finite, was NaN", |t| {
                t[5].start = Some(Start::Real(f64::NAN))
            }),
            (
                "output \"torque\" depends on value reference 12, which is not an input",
                |t| t[2].dependencies = Some(vec![12]),
            ),
        ];
        for (expected, edit) in cases {
            let message = error_of(edit);
            assert!(
                message.starts_with("modelDescription of T: ") && message.contains(expected),
                "expected {expected:?}, got {message:?}"
            );
        }
        let mut duplicate = table();
        duplicate.push(duplicate[1].clone());
        let message = write("T", "{g}", &INFO, &duplicate)
            .unwrap_err()
            .to_string();
        assert!(message.contains("\"gear\" is declared twice"), "{message}");
        let message = error_of(|t| t[5].dependencies = Some(vec![1]));
        assert!(
            message.contains("variable \"k\": dependencies are declared of outputs only"),
            "{message}"
        );
    }

    #[test]
    fn a_bad_default_experiment_is_refused() {
        let info = ModelInfo {
            default_experiment: DefaultExperiment {
                start_time_s: 1.0,
                stop_time_s: 1.0,
                step_size_s: 0.1,
            },
            ..INFO
        };
        let message = write("T", "{g}", &info, &table()).unwrap_err().to_string();
        assert!(
            message.contains("expected startTime < stopTime") && message.contains("stopTime 1"),
            "{message}"
        );
    }

    #[test]
    fn a_committed_file_that_differs_is_named_with_its_line_and_the_command() {
        let written = written();
        assert_eq!(compare_text("T.xml", &written, &written), Ok(()));
        let edited = written.replacen("stopTime=\"2.5\"", "stopTime=\"3\"", 1);
        let message = compare_text("T.xml", &edited, &written).unwrap_err();
        let line = written
            .lines()
            .position(|l| l.contains("stopTime"))
            .unwrap()
            + 1;
        assert!(
            message.starts_with(&format!(
                "T.xml is not what its variable table gives: line {line} is "
            )) && message.contains("stopTime=\\\"3\\\"")
                && message.ends_with("run `cargo xtask gen model-descriptions`"),
            "{message}"
        );
        let shorter = &written[..written.len() - "</fmiModelDescription>\n".len()];
        let message = compare_text("T.xml", shorter, &written).unwrap_err();
        assert!(message.contains("it ends before line"), "{message}");
        let crlf = written.replace('\n', "\r\n");
        let message = compare_text("T.xml", &crlf, &written).unwrap_err();
        assert!(message.contains("line ends"), "{message}");
    }

    #[test]
    fn escape_covers_markup_quotes_and_control_whitespace() {
        assert_eq!(
            escape("a<b>&\"c\"\n\t'"),
            "a&lt;b&gt;&amp;&quot;c&quot;&#10;&#9;'"
        );
    }
}
