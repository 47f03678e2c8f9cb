//! One component of a running system: its FMU and instance, the value buffers of its inputs
//! and outputs, and what feeds its inputs.

use crankcheck_fmi2_import::model_description::{ScalarVariable, VariableType};
use crankcheck_fmi2_import::{CallError, Fmu, Instance, Status};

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
        Ok(worst)
    }
}

/// A record column: component, kind, output slot.
pub(super) struct Column {
    pub(super) comp: usize,
    pub(super) kind: Kind,
    pub(super) slot: usize,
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

/// The output slot (kind, slot, component) a system output connector records.
pub(super) fn system_output_slot(
    comps: &mut [Comp],
    so: &SystemPortSpec,
) -> Result<(Kind, usize, usize), MasterError> {
    let bad = |message: String| MasterError::Variable {
        origin: so.origin.clone(),
        message,
    };
    let k = comps
        .iter()
        .position(|c| c.name == so.element)
        .ok_or_else(|| bad(format!("no component \"{}\"", so.element)))?;
    let var = comps[k].variable(&so.connector, &so.origin)?.clone();
    let kind = kind_of(&var).ok_or_else(|| {
        bad(format!(
            "String variable \"{}\" cannot be recorded",
            var.name
        ))
    })?;
    let slot = comps[k].outputs.slot(kind, var.value_reference);
    Ok((kind, slot, k))
}
