//! Resolving the system: every component loaded and instantiated, every name of the system
//! description, the input files and `--record` turned into value references and buffer slots.

use std::sync::Arc;

use crankcheck_fmi2_import::model_description::{
    Causality, ScalarVariable, Variability, VariableType,
};
use crankcheck_fmi2_import::{Fmu, Logger};

use super::component::{
    Buffers, Column, Comp, CsvFeed, Kind, Link, TextFeed, kind_of, split_name, system_output_column,
};
use super::spec::{ConnectionSpec, MasterError, RunOptions, SystemPortSpec, SystemSpec};
use crate::input::{InputTable, Interpolation};
use crate::num::short;
use crate::ssp::ConnectorType;

/// The system after resolution: components in declaration order, the Gauss–Seidel order and
/// the recorded columns with their header.
pub(super) struct System {
    /// The components, in declaration order.
    pub(super) comps: Vec<Comp>,
    /// Gauss–Seidel order (indices into `comps`).
    pub(super) order: Vec<usize>,
    /// The recorded columns.
    pub(super) columns: Vec<Column>,
    /// The CSV header: `time`, the columns, `status`.
    pub(super) header: Vec<String>,
}

/// An input already fed by a connection, a system input or a CSV column: component, value
/// reference, kind (`None` for a String), where the feed was declared.
type Fed = Vec<(usize, u32, Option<Kind>, String)>;

/// A component input a system input connector drives: component, kind, slot, factor, offset,
/// interpolation.
type Target = (usize, Kind, usize, f64, f64, Interpolation);

impl System {
    /// Loads every component, checks its declared connectors and resolves connections, system
    /// connectors, CSV inputs and the recorded columns.
    pub(super) fn resolve(
        spec: &SystemSpec,
        options: &RunOptions,
        logger: &Logger,
    ) -> Result<Self, MasterError> {
        let mut comps = load(spec, logger)?;
        check_connectors(spec, &comps)?;
        let mut fed = Fed::new();
        let edges = resolve_connections(&spec.connections, &mut comps, &mut fed)?;
        let mut system_inputs = resolve_system_inputs(&spec.system_inputs, &mut comps, &mut fed)?;
        resolve_csv_inputs(
            spec,
            &options.inputs,
            &mut comps,
            &mut fed,
            &mut system_inputs,
        )?;
        resolve_text_inputs(spec, &options.inputs, &mut comps, &mut fed)?;
        let (columns, header) = resolve_columns(spec, &options.record, &mut comps)?;
        let order = super::stepping::gauss_seidel_order(comps.len(), &edges);
        Ok(Self {
            comps,
            order,
            columns,
            header,
        })
    }
}

/// Opens every component's FMU and instantiates it (instance name = component name).
fn load(spec: &SystemSpec, logger: &Logger) -> Result<Vec<Comp>, MasterError> {
    let mut comps: Vec<Comp> = Vec::with_capacity(spec.components.len());
    for component in &spec.components {
        let import = |source| MasterError::Import {
            component: component.name.clone(),
            source,
        };
        let fmu = Fmu::open_source(&component.fmu).map_err(import)?;
        let instance = fmu
            .instantiate(&component.name, Arc::clone(logger), false)
            .map_err(import)?;
        comps.push(Comp {
            name: component.name.clone(),
            instance,
            fmu,
            inputs: Buffers::default(),
            outputs: Buffers::default(),
            links: Vec::new(),
            feeds: Vec::new(),
            text_inputs: Default::default(),
            text_outputs: Default::default(),
            text_feeds: Vec::new(),
        });
    }
    Ok(comps)
}

/// Checks that every connector a component declares exists in its FMU with the declared type.
fn check_connectors(spec: &SystemSpec, comps: &[Comp]) -> Result<(), MasterError> {
    for (component, comp) in spec.components.iter().zip(comps) {
        for connector in &component.connectors {
            let origin = format!(
                "{}: line {}: connector \"{}\" of component \"{}\"",
                component.origin.file.display(),
                connector.line,
                connector.name,
                component.name
            );
            let var = comp.variable(&connector.name, &origin)?;
            let Some(declared) = connector.kind_type else {
                continue;
            };
            let matches = match declared {
                ConnectorType::Real => var.kind == VariableType::Real,
                ConnectorType::Integer => {
                    matches!(var.kind, VariableType::Integer | VariableType::Enumeration)
                }
                ConnectorType::Enumeration => var.kind == VariableType::Enumeration,
                ConnectorType::Boolean => var.kind == VariableType::Boolean,
                ConnectorType::String => var.kind == VariableType::String,
                ConnectorType::Binary => false,
            };
            if !matches {
                return Err(MasterError::Variable {
                    origin,
                    message: format!(
                        "declared as {declared:?} but variable \"{}\" of \"{}\" is {:?}",
                        var.name, component.name, var.kind
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The feed already declared for input `vr` of kind `kind` of component `k`, if any.
fn first_feed(fed: &Fed, k: usize, vr: u32, kind: Option<Kind>) -> Option<&str> {
    fed.iter()
        .find(|(d, v, kd, _)| *d == k && *v == vr && *kd == kind)
        .map(|(_, _, _, origin)| origin.as_str())
}

/// Linear interpolation for continuous Real variables, sample-and-hold for everything else.
fn interpolation_of(var: &ScalarVariable) -> Interpolation {
    if var.kind == VariableType::Real
        && !matches!(
            var.variability,
            Variability::Discrete | Variability::Tunable
        )
    {
        Interpolation::Linear
    } else {
        Interpolation::Hold
    }
}

/// Resolves the connections between components into links; returns the connection graph's
/// edges (source, destination).
fn resolve_connections(
    connections: &[ConnectionSpec],
    comps: &mut [Comp],
    fed: &mut Fed,
) -> Result<Vec<(usize, usize)>, MasterError> {
    let mut edges = Vec::new();
    for c in connections {
        let unknown = |element: &str| MasterError::Variable {
            origin: c.origin.clone(),
            message: format!("no component \"{element}\""),
        };
        let index_of = |name: &str| comps.iter().position(|comp| comp.name == name);
        let s = index_of(&c.start_element).ok_or_else(|| unknown(&c.start_element))?;
        let d = index_of(&c.end_element).ok_or_else(|| unknown(&c.end_element))?;
        let sv = comps[s].variable(&c.start_connector, &c.origin)?.clone();
        let dv = comps[d].variable(&c.end_connector, &c.origin)?.clone();
        let (sk, dk) = check_connection(c, &sv, &dv)?;
        if let Some(first) = first_feed(fed, d, dv.value_reference, Some(dk)) {
            return Err(MasterError::Variable {
                origin: c.origin.clone(),
                message: format!(
                    "{}.{} is already fed by {first}",
                    c.end_element, c.end_connector
                ),
            });
        }
        fed.push((d, dv.value_reference, Some(dk), c.origin.clone()));
        let source_slot = comps[s].outputs.slot(sk, sv.value_reference);
        let slot = comps[d].inputs.slot(dk, dv.value_reference);
        comps[d].links.push(Link {
            source: s,
            source_kind: sk,
            source_slot,
            kind: dk,
            slot,
            factor: c.factor,
            offset: c.offset,
        });
        edges.push((s, d));
    }
    Ok(edges)
}

/// Checks the kinds and causalities of a connection's two ends; returns their kinds.
fn check_connection(
    c: &ConnectionSpec,
    sv: &ScalarVariable,
    dv: &ScalarVariable,
) -> Result<(Kind, Kind), MasterError> {
    let bad = |message: String| MasterError::Variable {
        origin: c.origin.clone(),
        message,
    };
    let (Some(sk), Some(dk)) = (kind_of(sv), kind_of(dv)) else {
        return Err(bad(format!(
            "{}.{} → {}.{}: String connections are not supported",
            c.start_element, c.start_connector, c.end_element, c.end_connector
        )));
    };
    let compatible = sk == dk || dk == Kind::Real;
    if !compatible {
        return Err(bad(format!(
            "{}.{} ({sk:?}) cannot feed {}.{} ({dk:?})",
            c.start_element, c.start_connector, c.end_element, c.end_connector
        )));
    }
    if (c.factor != 1.0 || c.offset != 0.0) && dk != Kind::Real {
        return Err(bad(format!(
            "a linear transformation needs a Real destination, {}.{} is {dk:?}",
            c.end_element, c.end_connector
        )));
    }
    if !matches!(
        sv.causality,
        Causality::Output
            | Causality::CalculatedParameter
            | Causality::Parameter
            | Causality::Local
    ) {
        return Err(bad(format!(
            "{}.{} has causality {:?} and cannot be the start of a connection",
            c.start_element, c.start_connector, sv.causality
        )));
    }
    if dv.causality != Causality::Input {
        return Err(bad(format!(
            "{}.{} has causality {:?}; only inputs can be the end of a connection",
            c.end_element, c.end_connector, dv.causality
        )));
    }
    Ok((sk, dk))
}

/// Resolves the system's own input connectors into the component inputs they drive (set to
/// their value for 0 until a CSV column drives them); returns the targets per connector name.
fn resolve_system_inputs(
    ports: &[SystemPortSpec],
    comps: &mut [Comp],
    fed: &mut Fed,
) -> Result<Vec<(String, Vec<Target>)>, MasterError> {
    let mut system_inputs: Vec<(String, Vec<Target>)> = Vec::new();
    for si in ports {
        let bad = |message: String| MasterError::Variable {
            origin: si.origin.clone(),
            message,
        };
        let k = comps
            .iter()
            .position(|c| c.name == si.element)
            .ok_or_else(|| bad(format!("no component \"{}\"", si.element)))?;
        let var = comps[k].variable(&si.connector, &si.origin)?.clone();
        if var.causality != Causality::Input {
            return Err(bad(format!(
                "system input \"{}\" → {}.{}: only inputs can be fed",
                si.name, si.element, si.connector
            )));
        }
        let kind = kind_of(&var)
            .ok_or_else(|| bad(format!("String variable \"{}\" cannot be fed", var.name)))?;
        if (si.factor != 1.0 || si.offset != 0.0) && kind != Kind::Real {
            return Err(bad(format!(
                "a linear transformation needs a Real destination, {}.{} is {kind:?}",
                si.element, si.connector
            )));
        }
        if let Some(first) = first_feed(fed, k, var.value_reference, Some(kind)) {
            return Err(bad(format!(
                "{}.{} is already fed by {first}",
                si.element, si.connector
            )));
        }
        fed.push((k, var.value_reference, Some(kind), si.origin.clone()));
        let slot = comps[k].inputs.slot(kind, var.value_reference);
        // Until a CSV column drives it, the system input is 0.
        let initial = if kind == Kind::Real { si.offset } else { 0.0 };
        comps[k].inputs.put(kind, slot, initial);
        let target = (k, kind, slot, si.factor, si.offset, interpolation_of(&var));
        match system_inputs.iter_mut().find(|(n, _)| *n == si.name) {
            Some((_, targets)) => targets.push(target),
            None => system_inputs.push((si.name.clone(), vec![target])),
        }
    }
    Ok(system_inputs)
}

/// The first value of `values` an Integer input cannot take (not integral or out of range).
fn non_integer(values: &[f64]) -> Option<f64> {
    values
        .iter()
        .copied()
        .find(|v| v.fract() != 0.0 || v.abs() > f64::from(i32::MAX))
}

/// Resolves every CSV input column: a system input connector of that name, else a component
/// variable (`component.variable`, or the plain name for a single FMU).
fn resolve_csv_inputs(
    spec: &SystemSpec,
    tables: &[InputTable],
    comps: &mut [Comp],
    fed: &mut Fed,
    system_inputs: &mut [(String, Vec<Target>)],
) -> Result<(), MasterError> {
    for (ti, table) in tables.iter().enumerate() {
        for (ci, (column, values)) in table.columns.iter().enumerate() {
            let origin = format!("{}: column \"{column}\"", table.path.display());
            let bad = |message: String| MasterError::Variable {
                origin: origin.clone(),
                message,
            };
            if let Some((_, targets)) = system_inputs.iter_mut().find(|(n, _)| n == column) {
                if targets.is_empty() {
                    return Err(bad(
                        "the system input is already driven by another column".into()
                    ));
                }
                for (k, kind, slot, factor, offset, how) in targets.drain(..) {
                    if kind == Kind::Integer
                        && let Some(v) = non_integer(values)
                    {
                        return Err(bad(format!(
                            "an Integer input of \"{}\" gets the non-integer value {}",
                            comps[k].name,
                            short(v)
                        )));
                    }
                    comps[k].feeds.push(CsvFeed {
                        table: ti,
                        column: ci,
                        how,
                        kind,
                        slot,
                        factor,
                        offset,
                    });
                }
                continue;
            }
            let (k, var_name) = split_name(comps, column, spec.single_fmu)
                .ok_or_else(|| bad("names no component (expected component.variable)".into()))?;
            let var = comps[k].variable(&var_name, &origin)?.clone();
            if var.causality != Causality::Input && var.variability != Variability::Tunable {
                return Err(bad(format!(
                    "variable \"{}\" of \"{}\" is neither an input nor tunable",
                    var.name, comps[k].name
                )));
            }
            let kind = kind_of(&var)
                .ok_or_else(|| bad(format!("String variable \"{}\" cannot be driven", var.name)))?;
            if kind == Kind::Integer
                && let Some(v) = non_integer(values)
            {
                return Err(bad(format!(
                    "Integer variable \"{}\" gets the non-integer value {}",
                    var.name,
                    short(v)
                )));
            }
            if let Some(first) = first_feed(fed, k, var.value_reference, Some(kind)) {
                return Err(bad(format!(
                    "\"{}.{}\" is already fed by {first}",
                    comps[k].name, var.name
                )));
            }
            fed.push((k, var.value_reference, Some(kind), origin.clone()));
            let slot = comps[k].inputs.slot(kind, var.value_reference);
            comps[k].feeds.push(CsvFeed {
                table: ti,
                column: ci,
                how: interpolation_of(&var),
                kind,
                slot,
                factor: 1.0,
                offset: 0.0,
            });
        }
    }
    Ok(())
}

/// The recorded columns and the CSV header: every output of every component, then the
/// system's output connectors; or the `--record` names in their order.
fn resolve_columns(
    spec: &SystemSpec,
    record: &[String],
    comps: &mut [Comp],
) -> Result<(Vec<Column>, Vec<String>), MasterError> {
    let mut columns = Vec::new();
    let mut header = vec!["time".to_string()];
    if record.is_empty() {
        for k in 0..comps.len() {
            let outs: Vec<ScalarVariable> = comps[k]
                .fmu
                .model_description()
                .outputs()
                .cloned()
                .collect();
            for var in outs {
                columns.push(Column::of(comps, k, &var));
                header.push(format!("{}.{}", comps[k].name, var.name));
            }
        }
        for so in &spec.system_outputs {
            columns.push(system_output_column(comps, so)?);
            header.push(so.name.clone());
        }
    } else {
        for wanted in record {
            let (column, name) = record_column(spec, wanted, comps)?;
            columns.push(column);
            header.push(name);
        }
    }
    header.push("status".to_string());
    Ok((columns, header))
}

/// The column a `--record` name means (a system output connector, else `component.variable`)
/// and its header.
fn record_column(
    spec: &SystemSpec,
    wanted: &str,
    comps: &mut [Comp],
) -> Result<(Column, String), MasterError> {
    if let Some(so) = spec.system_outputs.iter().find(|so| so.name == wanted) {
        return Ok((system_output_column(comps, so)?, so.name.clone()));
    }
    let origin = format!("--record {wanted}");
    let (k, var_name) =
        split_name(comps, wanted, spec.single_fmu).ok_or_else(|| MasterError::Variable {
            origin: origin.clone(),
            message: "names no component (expected component.variable)".into(),
        })?;
    let var = comps[k].variable(&var_name, &origin)?.clone();
    let name = format!("{}.{}", comps[k].name, var.name);
    Ok((Column::of(comps, k, &var), name))
}

/// Resolves every text column of the CSV inputs: each drives a String input (or tunable
/// String parameter) of a component, sampled and held.
fn resolve_text_inputs(
    spec: &SystemSpec,
    tables: &[InputTable],
    comps: &mut [Comp],
    fed: &mut Fed,
) -> Result<(), MasterError> {
    for (ti, table) in tables.iter().enumerate() {
        for (ci, (column, values)) in table.texts.iter().enumerate() {
            let origin = format!("{}: column \"{column}\"", table.path.display());
            let bad = |message: String| MasterError::Variable {
                origin: origin.clone(),
                message,
            };
            let (k, var_name) = split_name(comps, column, spec.single_fmu)
                .ok_or_else(|| bad("names no component (expected component.variable)".into()))?;
            let var = comps[k].variable(&var_name, &origin)?.clone();
            if var.kind != VariableType::String
                || (var.causality != Causality::Input && var.variability != Variability::Tunable)
            {
                return Err(bad(format!(
                    "variable \"{}\" of \"{}\" is not a String input",
                    var.name, comps[k].name
                )));
            }
            if let Some(text) = values.iter().find(|v| v.contains('\0')) {
                return Err(bad(format!(
                    "the text {text:?} holds a NUL character, which FMI strings cannot"
                )));
            }
            if let Some(first) = first_feed(fed, k, var.value_reference, None) {
                return Err(bad(format!(
                    "\"{}.{}\" is already fed by {first}",
                    comps[k].name, var.name
                )));
            }
            fed.push((k, var.value_reference, None, origin.clone()));
            let slot = comps[k].text_inputs.slot(var.value_reference);
            comps[k].text_feeds.push(TextFeed {
                table: ti,
                column: ci,
                slot,
            });
        }
    }
    Ok(())
}
