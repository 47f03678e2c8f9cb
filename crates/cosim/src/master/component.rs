//! One component of a running system: its FMU and instance, the value buffers of its inputs
//! and outputs, and what feeds its inputs.

use crankcheck_fmi2_import::model_description::{ScalarVariable, VariableType};
use crankcheck_fmi2_import::{CallError, Fmu, ImportError, Instance, Status};

use super::spec::{MasterError, SystemPortSpec};
use crate::input::Interpolation;

/// The value kinds the master exchanges as numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Real,
    Integer,
    Boolean,
}

/// The numeric kind of a variable (`None` for a String).
pub(super) fn kind_of(v: &ScalarVariable) -> Option<Kind> {
    match v.kind {
        VariableType::Real => Some(Kind::Real),
        VariableType::Integer | VariableType::Enumeration => Some(Kind::Integer),
        VariableType::Boolean => Some(Kind::Boolean),
        VariableType::String => None,
    }
}

/// Value references and values of one direction (inputs or outputs) of a component.
#[derive(Default)]
pub(super) struct Buffers {
    pub(super) real_vrs: Vec<u32>,
    pub(super) real: Vec<f64>,
    pub(super) int_vrs: Vec<u32>,
    pub(super) int: Vec<i32>,
    pub(super) bool_vrs: Vec<u32>,
    pub(super) boolean: Vec<bool>,
}

/// The index of `vr` in `vrs`, appended (with a default value) if it is not there yet.
fn find_or_push<T: Default>(vrs: &mut Vec<u32>, values: &mut Vec<T>, vr: u32) -> usize {
    if let Some(i) = vrs.iter().position(|&v| v == vr) {
        return i;
    }
    vrs.push(vr);
    values.push(T::default());
    vrs.len() - 1
}

impl Buffers {
    /// The slot of `vr` among the values of `kind`, added if new.
    pub(super) fn slot(&mut self, kind: Kind, vr: u32) -> usize {
        match kind {
            Kind::Real => find_or_push(&mut self.real_vrs, &mut self.real, vr),
            Kind::Integer => find_or_push(&mut self.int_vrs, &mut self.int, vr),
            Kind::Boolean => find_or_push(&mut self.bool_vrs, &mut self.boolean, vr),
        }
    }

    /// The value in a slot, as a number.
    pub(super) fn get(&self, kind: Kind, i: usize) -> f64 {
        match kind {
            Kind::Real => self.real[i],
            Kind::Integer => f64::from(self.int[i]),
            Kind::Boolean => f64::from(u8::from(self.boolean[i])),
        }
    }

    /// Stores a number into a slot of `kind`.
    pub(super) fn put(&mut self, kind: Kind, i: usize, v: f64) {
        match kind {
            Kind::Real => self.real[i] = v,
            // Integer sources and integral CSV columns only (checked at setup).
            Kind::Integer => self.int[i] = v as i32,
            Kind::Boolean => self.boolean[i] = v != 0.0,
        }
    }
}

/// A connection as the destination sees it: which source slot feeds which input slot.
#[derive(Debug, Clone, Copy)]
pub(super) struct Link {
    pub(super) source: usize,
    pub(super) source_kind: Kind,
    pub(super) source_slot: usize,
    pub(super) kind: Kind,
    pub(super) slot: usize,
    pub(super) factor: f64,
    pub(super) offset: f64,
}

/// A CSV input column feeding an input slot.
#[derive(Debug, Clone, Copy)]
pub(super) struct CsvFeed {
    pub(super) table: usize,
    pub(super) column: usize,
    pub(super) how: Interpolation,
    pub(super) kind: Kind,
    pub(super) slot: usize,
    pub(super) factor: f64,
    pub(super) offset: f64,
}

/// Value references and values of the String variables of one direction of a component.
#[derive(Default)]
pub(super) struct Texts {
    pub(super) vrs: Vec<u32>,
    pub(super) values: Vec<String>,
}

impl Texts {
    /// The slot of `vr`, added (empty) if new.
    pub(super) fn slot(&mut self, vr: u32) -> usize {
        find_or_push(&mut self.vrs, &mut self.values, vr)
    }
}

/// A String column of a CSV input feeding a String input slot (sample-and-hold).
#[derive(Debug, Clone, Copy)]
pub(super) struct TextFeed {
    pub(super) table: usize,
    pub(super) column: usize,
    pub(super) slot: usize,
}

/// A loaded, instantiated component.
pub(super) struct Comp {
    pub(super) name: String,
    // Dropped before `fmu` (field order), so the instance is freed while the library and the
    // unpacked folder still exist.
    pub(super) instance: Instance,
    pub(super) fmu: Fmu,
    pub(super) inputs: Buffers,
    pub(super) outputs: Buffers,
    pub(super) links: Vec<Link>,
    pub(super) feeds: Vec<CsvFeed>,
    /// String inputs (set from CSV columns).
    pub(super) text_inputs: Texts,
    /// String outputs (recorded).
    pub(super) text_outputs: Texts,
    pub(super) text_feeds: Vec<TextFeed>,
}

impl Comp {
    /// The variable `name` of the component's FMU (`origin` says where it was named).
    pub(super) fn variable<'a>(
        &'a self,
        name: &str,
        origin: &str,
    ) -> Result<&'a ScalarVariable, MasterError> {
        self.fmu
            .model_description()
            .variable(name)
            .ok_or_else(|| MasterError::Variable {
                origin: origin.to_string(),
                message: format!(
                    "component \"{}\" ({}) has no variable \"{name}\"",
                    self.name,
                    self.fmu.source().display()
                ),
            })
    }

    /// Sets every input buffer, one batched call per type.
    pub(super) fn set_inputs(&mut self) -> Result<Status, CallError> {
        let mut worst = Status::Ok;
        let b = &self.inputs;
        if !b.real_vrs.is_empty() {
            worst = worst.max(self.instance.set_real(&b.real_vrs, &b.real)?);
        }
        if !b.int_vrs.is_empty() {
            worst = worst.max(self.instance.set_integer(&b.int_vrs, &b.int)?);
        }
        if !b.bool_vrs.is_empty() {
            worst = worst.max(self.instance.set_boolean(&b.bool_vrs, &b.boolean)?);
        }
        if !self.text_inputs.vrs.is_empty() {
            worst = worst.max(self.set_texts()?);
        }
        Ok(worst)
    }

    /// Reads every output buffer, one batched call per type.
    pub(super) fn get_outputs(&mut self) -> Result<Status, CallError> {
        let mut worst = Status::Ok;
        let b = &mut self.outputs;
        if !b.real_vrs.is_empty() {
            worst = worst.max(self.instance.get_real(&b.real_vrs, &mut b.real)?);
        }
        if !b.int_vrs.is_empty() {
            worst = worst.max(self.instance.get_integer(&b.int_vrs, &mut b.int)?);
        }
        if !b.bool_vrs.is_empty() {
            worst = worst.max(self.instance.get_boolean(&b.bool_vrs, &mut b.boolean)?);
        }
        let t = &mut self.text_outputs;
        if !t.vrs.is_empty() {
            // The strings are copied out of the FMU (one allocation per value and step).
            t.values = self.instance.get_string(&t.vrs)?;
        }
        Ok(worst)
    }

    /// Sets the String inputs (`fmi2SetString`); their text was checked for NUL bytes when
    /// the input file was resolved.
    fn set_texts(&mut self) -> Result<Status, CallError> {
        let t = &self.text_inputs;
        let values: Vec<&str> = t.values.iter().map(String::as_str).collect();
        match self.instance.set_string(&t.vrs, &values) {
            Ok(status) => Ok(status),
            Err(ImportError::Call(e)) => Err(e),
            Err(_) => Err(CallError {
                instance: self.name.clone(),
                function: "fmi2SetString",
                status: Status::Error,
            }),
        }
    }
}

/// What a record column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Cell {
    /// A value of the component's numeric output buffers.
    Number(Kind),
    /// One of the component's String outputs.
    Text,
}

/// A record column: component, what it holds, output slot.
pub(super) struct Column {
    pub(super) comp: usize,
    pub(super) kind: Cell,
    pub(super) slot: usize,
}

impl Column {
    /// The column of output `var` of component `k` (its slot added if new).
    pub(super) fn of(comps: &mut [Comp], k: usize, var: &ScalarVariable) -> Column {
        let comp = &mut comps[k];
        match kind_of(var) {
            Some(kind) => Column {
                comp: k,
                kind: Cell::Number(kind),
                slot: comp.outputs.slot(kind, var.value_reference),
            },
            None => Column {
                comp: k,
                kind: Cell::Text,
                slot: comp.text_outputs.slot(var.value_reference),
            },
        }
    }
}

/// Finds the component and variable a `component.variable` name means.
pub(super) fn split_name(comps: &[Comp], name: &str, single: bool) -> Option<(usize, String)> {
    let mut best: Option<(usize, String)> = None;
    for (i, c) in comps.iter().enumerate() {
        if let Some(rest) = name.strip_prefix(&c.name).and_then(|r| r.strip_prefix('.'))
            && best
                .as_ref()
                .is_none_or(|(j, _)| comps[*j].name.len() < c.name.len())
        {
            best = Some((i, rest.to_string()));
        }
    }
    if best.is_none() && single {
        return Some((0, name.to_string()));
    }
    best
}

/// The column a system output connector records.
pub(super) fn system_output_column(
    comps: &mut [Comp],
    so: &SystemPortSpec,
) -> Result<Column, MasterError> {
    let k = comps
        .iter()
        .position(|c| c.name == so.element)
        .ok_or_else(|| MasterError::Variable {
            origin: so.origin.clone(),
            message: format!("no component \"{}\"", so.element),
        })?;
    let var = comps[k].variable(&so.connector, &so.origin)?.clone();
    Ok(Column::of(comps, k, &var))
}
