//! Test support (built for the layer's tests only, with quick-xml as a dev-dependency):
//! reads a modelDescription.xml with an XML parser independent of the writer
//! ([`crate::model_description`]) and compares it with the variable table it was written from.
//!
//! Compared: `fmiVersion`, `guid`, the CoSimulation `modelIdentifier` (and that there is no
//! ModelExchange element), then for every ScalarVariable in order its name, value
//! reference, type, causality, variability, `initial`, start value, unit, display unit and
//! that it has a description; every unit used must be declared in UnitDefinitions;
//! ModelStructure/Outputs must list exactly the outputs, in order, with the declared
//! dependencies.

use crate::model::{Causality, Initial, Start, Variable};
use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};
use std::collections::BTreeMap;

/// A ScalarVariable as read from the XML.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct XmlVariable {
    pub attributes: BTreeMap<String, String>,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub type_element: String,
    pub type_attributes: BTreeMap<String, String>,
}

/// The parts of a modelDescription.xml that are checked.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelDescription {
    pub root: BTreeMap<String, String>,
    pub co_simulation: Option<BTreeMap<String, String>>,
    pub has_model_exchange: bool,
    pub units: Vec<String>,
    pub variables: Vec<XmlVariable>,
    /// ModelStructure/Outputs: (index, dependencies attribute).
    pub outputs: Vec<(usize, Option<String>)>,
}

fn attributes(element: &BytesStart<'_>) -> Result<BTreeMap<String, String>, String> {
    let mut map = BTreeMap::new();
    for attribute in element.attributes() {
        let attribute = attribute.map_err(|e| format!("bad attribute: {e}"))?;
        let key = attribute.key.as_ref().to_owned();
        let value = attribute
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| format!("attribute {key}: {e}"))?
            .into_owned();
        map.insert(key, value);
    }
    Ok(map)
}

/// Reads the checked parts of a modelDescription.xml.
pub fn parse(xml: &str) -> Result<ModelDescription, String> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut description = ModelDescription::default();
    let mut path: Vec<String> = Vec::new();
    loop {
        let position = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("XML error at byte {position}: {e}"))?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                path.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = element.name().as_ref().to_owned();
        let parent = path.last().map(String::as_str);
        match (parent, name.as_str()) {
            (None, "fmiModelDescription") => description.root = attributes(element)?,
            (Some("fmiModelDescription"), "CoSimulation") => {
                description.co_simulation = Some(attributes(element)?);
            }
            (Some("fmiModelDescription"), "ModelExchange") => description.has_model_exchange = true,
            (Some("UnitDefinitions"), "Unit") => {
                if let Some(unit) = attributes(element)?.get("name") {
                    description.units.push(unit.clone());
                }
            }
            (Some("ModelVariables"), "ScalarVariable") => {
                description.variables.push(XmlVariable {
                    attributes: attributes(element)?,
                    ..XmlVariable::default()
                });
            }
            (Some("ScalarVariable"), "Real" | "Integer" | "Boolean" | "String" | "Enumeration") => {
                if let Some(variable) = description.variables.last_mut() {
                    variable.type_element = name.clone();
                    variable.type_attributes = attributes(element)?;
                }
            }
            (Some("Outputs"), "Unknown") => {
                let attributes = attributes(element)?;
                let index = attributes
                    .get("index")
                    .and_then(|i| i.parse::<usize>().ok())
                    .ok_or_else(|| "Outputs/Unknown without a valid index".to_owned())?;
                description
                    .outputs
                    .push((index, attributes.get("dependencies").cloned()));
            }
            _ => {}
        }
        if !empty {
            path.push(name);
        }
    }
    Ok(description)
}

fn start_text(start: &Start) -> String {
    match start {
        Start::Real(v) => format!("{v}"),
        Start::Integer(v) => format!("{v}"),
        Start::Boolean(v) => format!("{v}"),
        Start::String(v) => v.clone(),
    }
}

fn start_matches(start: &Start, text: &str) -> bool {
    match start {
        Start::Real(v) => text
            .trim()
            .parse::<f64>()
            .is_ok_and(|x| x == *v || (x.is_nan() && v.is_nan())),
        Start::Integer(v) => text.trim().parse::<i32>() == Ok(*v),
        Start::Boolean(v) => match text.trim() {
            "true" | "1" => *v,
            "false" | "0" => !*v,
            _ => false,
        },
        Start::String(v) => text == v,
    }
}

fn compare_variable(index: usize, table: &Variable, xml: &XmlVariable, problems: &mut Vec<String>) {
    let name = &table.name;
    let mut differ = |what: &str, expected: String, actual: Option<&String>| {
        let actual = actual.map_or_else(|| "(absent)".to_owned(), |a| format!("\"{a}\""));
        problems.push(format!(
            "variable {index} \"{name}\": {what}: table has \"{expected}\", XML has {actual}"
        ));
    };
    let a = &xml.attributes;
    if a.get("name") != Some(&table.name) {
        differ("name", table.name.clone(), a.get("name"));
    }
    if a.get("valueReference") != Some(&table.value_reference.to_string()) {
        differ(
            "valueReference",
            table.value_reference.to_string(),
            a.get("valueReference"),
        );
    }
    if xml.type_element != table.ty.xml_name() {
        differ(
            "type",
            table.ty.xml_name().to_owned(),
            Some(&xml.type_element),
        );
    }
    let causality = a.get("causality").map_or("local", String::as_str);
    if causality != table.causality.xml_name() {
        differ(
            "causality",
            table.causality.xml_name().to_owned(),
            a.get("causality"),
        );
    }
    // FMI 2.0: the default variability is "continuous" for every type.
    let variability = a.get("variability").map_or("continuous", String::as_str);
    if variability != table.variability.xml_name() {
        differ(
            "variability",
            table.variability.xml_name().to_owned(),
            a.get("variability"),
        );
    }
    let initial = table.initial.map(Initial::xml_name);
    if a.get("initial").map(String::as_str) != initial {
        differ(
            "initial",
            initial.unwrap_or("(absent)").to_owned(),
            a.get("initial"),
        );
    }
    match (&table.start, xml.type_attributes.get("start")) {
        (None, None) => {}
        (Some(start), Some(text)) if start_matches(start, text) => {}
        (Some(start), actual) => differ("start", start_text(start), actual),
        (None, actual) => differ("start", "(absent)".to_owned(), actual),
    }
    if xml.type_attributes.get("unit") != table.unit.as_ref() {
        differ(
            "unit",
            table.unit.clone().unwrap_or_else(|| "(absent)".to_owned()),
            xml.type_attributes.get("unit"),
        );
    }
    if xml.type_attributes.get("displayUnit") != table.display_unit.as_ref() {
        differ(
            "displayUnit",
            table
                .display_unit
                .clone()
                .unwrap_or_else(|| "(absent)".to_owned()),
            xml.type_attributes.get("displayUnit"),
        );
    }
    if a.get("description").is_none_or(|d| d.trim().is_empty()) {
        problems.push(format!(
            "variable {index} \"{name}\": no description in the XML"
        ));
    }
}

/// Every disagreement between `xml` and the model's table (empty: they agree).
pub fn check_against(
    xml: &str,
    model_identifier: &str,
    guid: &str,
    table: &[Variable],
) -> Vec<String> {
    let description = match parse(xml) {
        Ok(description) => description,
        Err(error) => return vec![error],
    };
    let mut problems = Vec::new();
    if description.root.get("fmiVersion").map(String::as_str) != Some("2.0") {
        problems.push(format!(
            "fmiVersion: expected \"2.0\", was {:?}",
            description.root.get("fmiVersion")
        ));
    }
    if description.root.get("guid").map(String::as_str) != Some(guid) {
        problems.push(format!(
            "guid: the binary has \"{guid}\", the XML {:?}",
            description.root.get("guid")
        ));
    }
    match &description.co_simulation {
        None => problems.push("no CoSimulation element".to_owned()),
        Some(cs) => {
            if cs.get("modelIdentifier").map(String::as_str) != Some(model_identifier) {
                problems.push(format!(
                    "CoSimulation modelIdentifier: expected \"{model_identifier}\", was {:?}",
                    cs.get("modelIdentifier")
                ));
            }
        }
    }
    if description.has_model_exchange {
        problems
            .push("the XML declares ModelExchange, the binary is Co-Simulation only".to_owned());
    }
    if description.variables.len() != table.len() {
        problems.push(format!(
            "number of variables: table has {}, XML has {}",
            table.len(),
            description.variables.len()
        ));
    }
    for (index, (row, xml_variable)) in table.iter().zip(&description.variables).enumerate() {
        compare_variable(index + 1, row, xml_variable, &mut problems);
    }
    for row in table {
        if let Some(unit) = &row.unit
            && !description.units.contains(unit)
        {
            problems.push(format!(
                "variable \"{}\": unit \"{unit}\" is not in UnitDefinitions",
                row.name
            ));
        }
    }
    let expected_outputs: Vec<usize> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let actual_outputs: Vec<usize> = description.outputs.iter().map(|(i, _)| *i).collect();
    if expected_outputs != actual_outputs {
        problems.push(format!(
            "ModelStructure/Outputs: expected indices {expected_outputs:?}, XML has {actual_outputs:?}"
        ));
    }
    for (index, dependencies) in &description.outputs {
        let Some(output) = index.checked_sub(1).and_then(|i| table.get(i)) else {
            continue;
        };
        let expected = output.dependencies.as_ref().map(|vrs| {
            let mut indices: Vec<usize> = vrs
                .iter()
                .filter_map(|vr| table.iter().position(|v| v.value_reference == *vr))
                .map(|i| i + 1)
                .collect();
            indices.sort_unstable();
            indices
        });
        let actual = dependencies.as_ref().map(|text| {
            text.split_whitespace()
                .filter_map(|i| i.parse::<usize>().ok())
                .collect::<Vec<_>>()
        });
        if expected != actual {
            problems.push(format!(
                "ModelStructure/Outputs: output {index} \"{}\": expected dependencies {expected:?}, XML has {actual:?}",
                output.name
            ));
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Vec<Variable> {
        vec![
            Variable::real_input("u", 1, 0.5, Some("N.m"), "input"),
            Variable::real_output("y", 2, Some("N.m"), "output").with_dependencies(&[1]),
            Variable::integer_parameter("n", 3, 2, "order"),
        ]
    }

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{g}">
  <CoSimulation modelIdentifier="T"/>
  <UnitDefinitions><Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input" description="input"><Real start="0.5" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" description="output"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="3" causality="parameter" variability="fixed" description="order"><Integer start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn agreeing_description_has_no_problems() {
        assert_eq!(
            check_against(XML, "T", "{g}", &table()),
            Vec::<String>::new()
        );
    }

    #[test]
    fn every_kind_of_disagreement_is_reported() {
        let cases = [
            (
                "valueReference=\"2\"",
                "valueReference=\"7\"",
                "valueReference",
            ),
            ("start=\"0.5\"", "start=\"0.25\"", "start"),
            ("<Integer start=\"2\"/>", "<Real start=\"2\"/>", "type"),
            ("causality=\"output\"", "causality=\"local\"", "causality"),
            (
                "variability=\"fixed\"",
                "variability=\"tunable\"",
                "variability",
            ),
            ("name=\"u\"", "name=\"v\"", "name"),
            ("<Real unit=\"N.m\"/>", "<Real/>", "unit"),
            (" description=\"order\"", "", "description"),
            ("<Unknown index=\"2\" dependencies=\"1\"/>", "", "Outputs"),
            ("dependencies=\"1\"", "dependencies=\"\"", "dependencies"),
            (
                "<Real start=\"0.5\" unit=\"N.m\"/>",
                "<Real start=\"0.5\" unit=\"N.m\" displayUnit=\"x\"/>",
                "displayUnit",
            ),
            ("guid=\"{g}\"", "guid=\"{h}\"", "guid"),
        ];
        for (from, to, what) in cases {
            let xml = XML.replacen(from, to, 1);
            assert_ne!(xml, XML, "{from} not in the XML");
            let problems = check_against(&xml, "T", "{g}", &table());
            assert!(
                problems.iter().any(|p| p.contains(what)),
                "changing {from} to {to} must report {what}: {problems:?}"
            );
        }
    }

    #[test]
    fn missing_variable_is_reported() {
        let mut rows = table();
        rows.push(Variable::real_output("z", 4, None, "another"));
        let problems = check_against(XML, "T", "{g}", &rows);
        assert!(
            problems.iter().any(|p| p.contains("number of variables")),
            "{problems:?}"
        );
    }
}
