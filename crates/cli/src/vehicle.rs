//! `vehicle.toml`: the vehicle's parameters, its table files and the signal nomination.
//!
//! The file has these sections (the demo vehicle's `examples/vehicle/vehicle.toml` is the
//! worked example; every key carries its unit in its name):
//!
//! - `[driveline]` (required): `final_drive_ratio`, `final_drive_efficiency`, `gear_ratios`
//!   (eight values, 1st to 8th gear);
//! - `[inertia]` (required): `output_kgm2`, `gearbox_kgm2`, `converter_kgm2`, `engine_kgm2`;
//! - `[wheel_sensors]`, `[filter]`, `[loss_iteration]`, `[comparison]`, `[gate]` (optional;
//!   a missing key takes the method's default, see [`ChainParameters::default`]); in
//!   `[wheel_sensors]`, `auto_zero_window_s = [start, end]` takes both sensor offsets from the
//!   mean raw torques of a standstill window of each log instead of `offset_*_Nm`; in
//!   `[comparison]`, `tolerance` (relative) and `tolerance_absolute_Nm` (the band's floor)
//!   give the band `max(tolerance·|τ_ref|, tolerance_absolute_Nm)`, and
//!   `include_clamped = true` judges samples with clamped table lookups too;
//! - `[tables]` (required): the four table files, relative to the toml file's folder;
//! - `[signals]` (required): for `time` and each chain input (`wheelTorqueLeft`,
//!   `wheelTorqueRight`, `engineSpeed`, `turbineSpeed`, `gearboxOutputSpeed`, `gear`,
//!   `oilTemperature`, `lockupClosed`, `referenceTorque`) the log column and its unit,
//!   e.g. `engineSpeed = { column = "sVcEc_n_Eng", unit = "rpm" }`. For MDF logs an entry may
//!   add `group` (the channel group's index, or its acquisition name or source) and
//!   `source` (the channel's source, or the part after `\` of INCA's `name\ETKC:1`) to pick
//!   one of several channels of the same name; `sample_rate_hz` (default 100) is the rate an
//!   MDF log recorded at several rates is aligned to (see `docs/mdf4.md`).
//!
//! Unknown keys are refused with their line and column, so a misspelt key never silently
//! falls back to a default.

use super::error::{InputError, line_column};
use super::units::{Quantity, Unit};
use crankcheck::params::{ChainParameters, GEAR_COUNT, MAX_LOSS_ITERATIONS, is_gate_gear};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A chain input (or the time base) that a log column is nominated for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Input {
    Time,
    WheelTorqueLeft,
    WheelTorqueRight,
    EngineSpeed,
    TurbineSpeed,
    GearboxOutputSpeed,
    Gear,
    OilTemperature,
    LockupClosed,
    ReferenceTorque,
}

impl Input {
    /// Every input, in the DVM FMU's order (time first).
    pub const ALL: [Input; 10] = [
        Input::Time,
        Input::WheelTorqueLeft,
        Input::WheelTorqueRight,
        Input::EngineSpeed,
        Input::TurbineSpeed,
        Input::GearboxOutputSpeed,
        Input::Gear,
        Input::OilTemperature,
        Input::LockupClosed,
        Input::ReferenceTorque,
    ];

    /// The name in `[signals]`, equal to the FMU input name.
    pub fn name(self) -> &'static str {
        match self {
            Input::Time => "time",
            Input::WheelTorqueLeft => "wheelTorqueLeft",
            Input::WheelTorqueRight => "wheelTorqueRight",
            Input::EngineSpeed => "engineSpeed",
            Input::TurbineSpeed => "turbineSpeed",
            Input::GearboxOutputSpeed => "gearboxOutputSpeed",
            Input::Gear => "gear",
            Input::OilTemperature => "oilTemperature",
            Input::LockupClosed => "lockupClosed",
            Input::ReferenceTorque => "referenceTorque",
        }
    }

    /// Looks an input up by its `[signals]` name.
    pub fn from_name(name: &str) -> Option<Input> {
        Input::ALL.into_iter().find(|input| input.name() == name)
    }

    /// The quantity the chain expects for this input.
    pub fn quantity(self) -> Quantity {
        match self {
            Input::Time => Quantity::Time,
            Input::WheelTorqueLeft | Input::WheelTorqueRight | Input::ReferenceTorque => {
                Quantity::Torque
            }
            Input::EngineSpeed | Input::TurbineSpeed | Input::GearboxOutputSpeed => Quantity::Speed,
            Input::OilTemperature => Quantity::Temperature,
            Input::Gear | Input::LockupClosed => Quantity::Dimensionless,
        }
    }

    /// Whether the column holds a flag (`0`/`1` or `true`/`false`).
    pub fn is_flag(self) -> bool {
        self == Input::LockupClosed
    }

    /// The index of this input in [`Input::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// One nominated log column: its header name and its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Nomination {
    pub input: Input,
    pub column: String,
    pub unit: Unit,
    /// MDF logs: the channel group to take the channel from.
    pub group: Option<GroupSelector>,
    /// MDF logs: the channel's source.
    pub source: Option<String>,
}

/// `group` of a nomination: a channel group's index in the file, or its name or source.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(untagged)]
pub enum GroupSelector {
    Index(usize),
    Name(String),
}

impl std::fmt::Display for GroupSelector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GroupSelector::Index(i) => write!(f, "{i}"),
            GroupSelector::Name(n) => write!(f, "`{n}`"),
        }
    }
}

/// The rate MDF logs recorded at several rates are aligned to, without `signals.sample_rate_hz`.
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 100.0;

/// The four table files of the chain, as absolute (or toml-relative resolved) paths.
#[derive(Debug, Clone, PartialEq)]
pub struct TablePaths {
    pub gearbox_loss: PathBuf,
    pub oil_pump_loss: PathBuf,
    pub converter: PathBuf,
    pub residual_loss: PathBuf,
}

/// A validated `vehicle.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// Free text from `[vehicle] name`, for reports.
    pub name: String,
    pub parameters: ChainParameters,
    pub tables: TablePaths,
    /// One nomination per [`Input`], in the order of [`Input::ALL`].
    pub signals: Vec<Nomination>,
    /// `wheel_sensors.auto_zero_window_s`: a standstill window `[start, end]` \[s\] of each log
    /// whose mean raw wheel torques become the sensor offsets.
    pub auto_zero_window_s: Option<(f64, f64)>,
    /// `signals.sample_rate_hz`: the rate of the common time base of a multi-rate MDF log.
    pub sample_rate_hz: f64,
    /// `comparison.include_clamped`: judge the samples whose table lookups were clamped (or
    /// whose gear a loss table lacks) too (default false: they are counted per plateau and
    /// left out of the verdict, the chain's result there being an extrapolation).
    pub include_clamped: bool,
}

impl Vehicle {
    /// The nomination of `input`.
    pub fn signal(&self, input: Input) -> &Nomination {
        &self.signals[input.index()]
    }

    /// Reads (a regular file, see [`super::input_file`]) and validates a `vehicle.toml`.
    pub fn load(path: &Path) -> Result<Vehicle, InputError> {
        let text = super::input_file::read_to_string(path)?;
        Vehicle::parse(&text, path)
    }

    /// Parses and validates the text of a `vehicle.toml` read from `path` (table paths are
    /// resolved against `path`'s folder).
    pub fn parse(text: &str, path: &Path) -> Result<Vehicle, InputError> {
        let file: VehicleFile = toml::from_str(text).map_err(|error| InputError::Toml {
            path: path.to_path_buf(),
            message: error.to_string().trim_end().to_string(),
        })?;
        let checker = Checker { text, path };
        let base = path.parent().unwrap_or(Path::new("."));
        let mut parameters = ChainParameters::default();

        parse_driveline(&checker, &file.driveline, &mut parameters)?;
        parse_inertia(&checker, &file.inertia, &mut parameters)?;
        let auto_zero_window_s = match &file.wheel_sensors {
            Some(w) => parse_wheel_sensors(&checker, w, &mut parameters)?,
            None => None,
        };
        if let Some(f) = &file.filter {
            parse_filter(&checker, f, &mut parameters)?;
        }
        if let Some(l) = &file.loss_iteration {
            parse_loss_iteration(&checker, l, &mut parameters)?;
        }
        let include_clamped = match &file.comparison {
            Some(c) => parse_comparison(&checker, c, &mut parameters)?,
            None => false,
        };
        if let Some(g) = &file.gate {
            parse_gate(&checker, g, &mut parameters)?;
        }

        let t = &file.tables;
        let tables = TablePaths {
            gearbox_loss: base.join(t.gearbox_loss.get_ref()),
            oil_pump_loss: base.join(t.oil_pump_loss.get_ref()),
            converter: base.join(t.converter.get_ref()),
            residual_loss: base.join(t.residual_loss.get_ref()),
        };

        let (signals, sample_rate_hz) = parse_signals(&checker, &file.signals)?;

        Ok(Vehicle {
            path: path.to_path_buf(),
            name: file
                .vehicle
                .and_then(|v| v.name)
                .unwrap_or_else(|| path.display().to_string()),
            parameters,
            tables,
            signals,
            auto_zero_window_s,
            sample_rate_hz,
            include_clamped,
        })
    }
}

/// `[driveline]`: the final drive ratio and efficiency and one positive ratio per gear.
fn parse_driveline(
    checker: &Checker<'_>,
    d: &DrivelineSection,
    parameters: &mut ChainParameters,
) -> Result<(), InputError> {
    parameters.final_drive_ratio =
        checker.positive(&d.final_drive_ratio, "driveline.final_drive_ratio")?;
    parameters.final_drive_efficiency = checker.check(
        &d.final_drive_efficiency,
        "driveline.final_drive_efficiency",
        |v| v > 0.0 && v <= 1.0,
        "expected 0 < efficiency ≤ 1",
    )?;
    let ratios = d.gear_ratios.get_ref();
    if ratios.len() != GEAR_COUNT {
        return Err(checker.error(
            &d.gear_ratios,
            "driveline.gear_ratios",
            format!(
                "expected {GEAR_COUNT} ratios (1st to {GEAR_COUNT}th gear), found {}",
                ratios.len()
            ),
        ));
    }
    for (slot, ratio) in parameters.gear_ratios.iter_mut().zip(ratios) {
        *slot = checker.positive(ratio, "driveline.gear_ratios")?;
    }
    Ok(())
}

/// `[inertia]`: the four inertias, each non-negative.
fn parse_inertia(
    checker: &Checker<'_>,
    i: &InertiaSection,
    parameters: &mut ChainParameters,
) -> Result<(), InputError> {
    parameters.inertia.output_kgm2 = checker.non_negative(&i.output_kgm2, "inertia.output_kgm2")?;
    parameters.inertia.gearbox_kgm2 =
        checker.non_negative(&i.gearbox_kgm2, "inertia.gearbox_kgm2")?;
    parameters.inertia.converter_kgm2 =
        checker.non_negative(&i.converter_kgm2, "inertia.converter_kgm2")?;
    parameters.inertia.engine_kgm2 = checker.non_negative(&i.engine_kgm2, "inertia.engine_kgm2")?;
    Ok(())
}

/// `[wheel_sensors]`: the standstill window for auto-zero (which excludes fixed offsets),
/// then the signs (±1), the gains (non-zero) and the fixed offsets (finite) of both sensors.
/// Returns the auto-zero window, if any.
fn parse_wheel_sensors(
    checker: &Checker<'_>,
    w: &WheelSensorsSection,
    parameters: &mut ChainParameters,
) -> Result<Option<(f64, f64)>, InputError> {
    let mut auto_zero_window_s = None;
    if let Some(window) = &w.auto_zero_window_s {
        let key = "wheel_sensors.auto_zero_window_s";
        let v = window.get_ref();
        if v.len() != 2 || !v.iter().all(|x| x.is_finite()) || v[0] >= v[1] {
            return Err(checker.error(
                window,
                key,
                format!("expected [start_s, end_s] with start < end, found {v:?}"),
            ));
        }
        if w.offset_left_Nm.is_some() || w.offset_right_Nm.is_some() {
            return Err(checker.error(
                window,
                key,
                "the offsets come from the standstill window: remove offset_left_Nm and \
                 offset_right_Nm, or the window"
                    .to_string(),
            ));
        }
        auto_zero_window_s = Some((v[0], v[1]));
    }
    let wheel = &mut parameters.wheel;
    for (value, slot, key) in [
        (
            &w.sign_left,
            &mut wheel.sign_left,
            "wheel_sensors.sign_left",
        ),
        (
            &w.sign_right,
            &mut wheel.sign_right,
            "wheel_sensors.sign_right",
        ),
    ] {
        if let Some(value) = value {
            *slot = checker.check(value, key, |v| v == 1.0 || v == -1.0, "expected +1 or -1")?;
        }
    }
    for (value, slot, key) in [
        (
            &w.gain_left,
            &mut wheel.gain_left,
            "wheel_sensors.gain_left",
        ),
        (
            &w.gain_right,
            &mut wheel.gain_right,
            "wheel_sensors.gain_right",
        ),
    ] {
        if let Some(value) = value {
            *slot = checker.check(value, key, |v| v != 0.0, "expected a non-zero gain")?;
        }
    }
    for (value, slot, key) in [
        (
            &w.offset_left_Nm,
            &mut wheel.offset_left_nm,
            "wheel_sensors.offset_left_Nm",
        ),
        (
            &w.offset_right_Nm,
            &mut wheel.offset_right_nm,
            "wheel_sensors.offset_right_Nm",
        ),
    ] {
        if let Some(value) = value {
            *slot = checker.finite(value, key)?;
        }
    }
    Ok(auto_zero_window_s)
}

/// `[filter]`: the Butterworth order (≥ 1) and cutoff frequency (positive).
fn parse_filter(
    checker: &Checker<'_>,
    f: &FilterSection,
    parameters: &mut ChainParameters,
) -> Result<(), InputError> {
    if let Some(order) = &f.order {
        let order =
            checker.check_int(order, "filter.order", |v| v >= 1, "expected an order ≥ 1")?;
        parameters.filter.order = order as usize;
    }
    if let Some(cutoff) = &f.cutoff_frequency_Hz {
        parameters.filter.cutoff_hz = checker.positive(cutoff, "filter.cutoff_frequency_Hz")?;
    }
    Ok(())
}

/// `[loss_iteration]`: the iteration limit of the loss inversions and their tolerance.
fn parse_loss_iteration(
    checker: &Checker<'_>,
    l: &LossIterationSection,
    parameters: &mut ChainParameters,
) -> Result<(), InputError> {
    if let Some(max) = &l.max_iterations {
        let max = checker.check_int(
            max,
            "loss_iteration.max_iterations",
            |v| (1..=i64::from(MAX_LOSS_ITERATIONS)).contains(&v),
            &format!("expected 1 to {MAX_LOSS_ITERATIONS} iterations"),
        )?;
        parameters.loss_iteration.max_iterations = max as u32;
    }
    if let Some(tol) = &l.tolerance_Nm {
        parameters.loss_iteration.tolerance_nm =
            checker.positive(tol, "loss_iteration.tolerance_Nm")?;
    }
    Ok(())
}

/// `[comparison]`: the tolerance band and the compensation switches; returns
/// `include_clamped` (false unless set).
fn parse_comparison(
    checker: &Checker<'_>,
    c: &ComparisonSection,
    parameters: &mut ChainParameters,
) -> Result<bool, InputError> {
    let mut include_clamped = false;
    if let Some(on) = c.include_clamped {
        include_clamped = on;
    }
    if let Some(tol) = &c.tolerance {
        parameters.tolerance = checker.check(
            tol,
            "comparison.tolerance",
            |v| v > 0.0 && v < 1.0,
            "expected a relative band 0 < tolerance < 1 (0.05 = ±5 %)",
        )?;
    }
    if let Some(floor) = &c.tolerance_absolute_Nm {
        parameters.tolerance_absolute_nm =
            checker.non_negative(floor, "comparison.tolerance_absolute_Nm")?;
    }
    if let Some(on) = c.compensate_engine_inertia {
        parameters.compensate_engine_inertia = on;
    }
    if let Some(on) = c.compensate_residual_loss {
        parameters.compensate_residual_loss = on;
    }
    Ok(include_clamped)
}

/// `[gate]`: the gear, the minimum oil temperature, the settling time after a shift and
/// whether the lock-up must be closed.
fn parse_gate(
    checker: &Checker<'_>,
    g: &GateSection,
    parameters: &mut ChainParameters,
) -> Result<(), InputError> {
    if let Some(gear) = &g.gear {
        let gear = checker.check_int(
            gear,
            "gate.gear",
            is_gate_gear,
            &format!("expected a forward gear 1 to {GEAR_COUNT} or -1 (reverse)"),
        )?;
        parameters.gate.gear = gear as i32;
    }
    if let Some(t) = &g.oil_min_temperature_degC {
        let t = checker.check(
            t,
            "gate.oil_min_temperature_degC",
            |v| v > -273.15,
            "expected a temperature above absolute zero",
        )?;
        parameters.gate.min_oil_temperature_k = Unit::DegC.to_si(t);
    }
    if let Some(s) = &g.settle_after_shift_s {
        parameters.gate.settle_after_shift_s =
            checker.non_negative(s, "gate.settle_after_shift_s")?;
    }
    if let Some(on) = g.require_lockup_closed {
        parameters.gate.require_lockup_closed = on;
    }
    Ok(())
}

/// `[signals]`: the common sample rate and one nomination per input — a known unit of the
/// input's quantity and a non-empty column, no column nominated twice. Returns the
/// nominations in the order of [`Input::ALL`] and the sample rate.
fn parse_signals(
    checker: &Checker<'_>,
    s: &SignalsSection,
) -> Result<(Vec<Nomination>, f64), InputError> {
    let sample_rate_hz = match &s.sample_rate_hz {
        Some(rate) => checker.positive(rate, "signals.sample_rate_hz")?,
        None => DEFAULT_SAMPLE_RATE_HZ,
    };
    let entries = [
        (Input::Time, &s.time),
        (Input::WheelTorqueLeft, &s.wheel_torque_left),
        (Input::WheelTorqueRight, &s.wheel_torque_right),
        (Input::EngineSpeed, &s.engine_speed),
        (Input::TurbineSpeed, &s.turbine_speed),
        (Input::GearboxOutputSpeed, &s.gearbox_output_speed),
        (Input::Gear, &s.gear),
        (Input::OilTemperature, &s.oil_temperature),
        (Input::LockupClosed, &s.lockup_closed),
        (Input::ReferenceTorque, &s.reference_torque),
    ];
    let mut signals = Vec::with_capacity(entries.len());
    for (input, entry) in entries {
        let key = format!("signals.{}.unit", input.name());
        let unit_text = entry.unit.get_ref();
        let expected = Unit::names_for(input.quantity());
        let unit = Unit::parse(unit_text).ok_or_else(|| {
            checker.error(
                &entry.unit,
                &key,
                format!(
                    "unknown unit `{unit_text}`; {} expects {}",
                    input.name(),
                    list(&expected)
                ),
            )
        })?;
        if unit.quantity() != input.quantity() {
            return Err(checker.error(
                &entry.unit,
                &key,
                format!(
                    "`{unit}` measures {}, but {} is {} (expected {})",
                    unit.quantity(),
                    input.name(),
                    input.quantity(),
                    list(&expected)
                ),
            ));
        }
        let column = entry.column.get_ref().trim().to_string();
        if column.is_empty() {
            return Err(checker.error(
                &entry.column,
                &format!("signals.{}.column", input.name()),
                "empty column name".to_string(),
            ));
        }
        signals.push(Nomination {
            input,
            column,
            unit,
            group: entry.group.clone(),
            source: entry.source.clone(),
        });
    }
    for (k, a) in signals.iter().enumerate() {
        if let Some(b) = signals[..k]
            .iter()
            .find(|b| b.column == a.column && b.group == a.group && b.source == a.source)
        {
            let entry = entries[k].1;
            return Err(checker.error(
                &entry.column,
                &format!("signals.{}.column", a.input.name()),
                format!(
                    "column `{}` is already nominated for {}",
                    a.column,
                    b.input.name()
                ),
            ));
        }
    }
    Ok((signals, sample_rate_hz))
}

fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(" or ")
}

/// Validates spanned values and builds errors with the key's line and column.
struct Checker<'a> {
    text: &'a str,
    path: &'a Path,
}

impl Checker<'_> {
    fn error<T>(&self, value: &Spanned<T>, key: &str, message: String) -> InputError {
        let (line, column) = line_column(self.text, value.span().start);
        InputError::Value {
            path: self.path.to_path_buf(),
            line,
            column,
            key: key.to_string(),
            message,
        }
    }

    fn check(
        &self,
        value: &Spanned<f64>,
        key: &str,
        ok: impl Fn(f64) -> bool,
        expected: &str,
    ) -> Result<f64, InputError> {
        let v = *value.get_ref();
        if v.is_finite() && ok(v) {
            Ok(v)
        } else {
            Err(self.error(
                value,
                key,
                format!("{expected}, found {}", crankcheck::params::format_number(v)),
            ))
        }
    }

    fn check_int(
        &self,
        value: &Spanned<i64>,
        key: &str,
        ok: impl Fn(i64) -> bool,
        expected: &str,
    ) -> Result<i64, InputError> {
        let v = *value.get_ref();
        if ok(v) {
            Ok(v)
        } else {
            Err(self.error(value, key, format!("{expected}, found {v}")))
        }
    }

    fn positive(&self, value: &Spanned<f64>, key: &str) -> Result<f64, InputError> {
        self.check(value, key, |v| v > 0.0, "expected a value > 0")
    }

    fn non_negative(&self, value: &Spanned<f64>, key: &str) -> Result<f64, InputError> {
        self.check(value, key, |v| v >= 0.0, "expected a value ≥ 0")
    }

    fn finite(&self, value: &Spanned<f64>, key: &str) -> Result<f64, InputError> {
        self.check(value, key, |_| true, "expected a finite number")
    }
}

// The file's schema. Field names are the keys of `vehicle.toml` (units in the names, so some
// are not snake case).

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    vehicle: Option<VehicleSection>,
    driveline: DrivelineSection,
    inertia: InertiaSection,
    wheel_sensors: Option<WheelSensorsSection>,
    filter: Option<FilterSection>,
    loss_iteration: Option<LossIterationSection>,
    comparison: Option<ComparisonSection>,
    gate: Option<GateSection>,
    tables: TablesSection,
    signals: SignalsSection,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleSection {
    name: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DrivelineSection {
    final_drive_ratio: Spanned<f64>,
    final_drive_efficiency: Spanned<f64>,
    gear_ratios: Spanned<Vec<Spanned<f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InertiaSection {
    output_kgm2: Spanned<f64>,
    gearbox_kgm2: Spanned<f64>,
    converter_kgm2: Spanned<f64>,
    engine_kgm2: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct WheelSensorsSection {
    sign_left: Option<Spanned<f64>>,
    sign_right: Option<Spanned<f64>>,
    gain_left: Option<Spanned<f64>>,
    gain_right: Option<Spanned<f64>>,
    offset_left_Nm: Option<Spanned<f64>>,
    offset_right_Nm: Option<Spanned<f64>>,
    auto_zero_window_s: Option<Spanned<Vec<f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct FilterSection {
    order: Option<Spanned<i64>>,
    cutoff_frequency_Hz: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct LossIterationSection {
    max_iterations: Option<Spanned<i64>>,
    tolerance_Nm: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct ComparisonSection {
    tolerance: Option<Spanned<f64>>,
    tolerance_absolute_Nm: Option<Spanned<f64>>,
    include_clamped: Option<bool>,
    compensate_engine_inertia: Option<bool>,
    compensate_residual_loss: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct GateSection {
    gear: Option<Spanned<i64>>,
    oil_min_temperature_degC: Option<Spanned<f64>>,
    settle_after_shift_s: Option<Spanned<f64>>,
    require_lockup_closed: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TablesSection {
    gearbox_loss: Spanned<String>,
    oil_pump_loss: Spanned<String>,
    converter: Spanned<String>,
    residual_loss: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
struct SignalsSection {
    time: SignalEntry,
    wheel_torque_left: SignalEntry,
    wheel_torque_right: SignalEntry,
    engine_speed: SignalEntry,
    turbine_speed: SignalEntry,
    gearbox_output_speed: SignalEntry,
    gear: SignalEntry,
    oil_temperature: SignalEntry,
    lockup_closed: SignalEntry,
    reference_torque: SignalEntry,
    #[serde(rename = "sample_rate_hz")]
    sample_rate_hz: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SignalEntry {
    column: Spanned<String>,
    unit: Spanned<String>,
    group: Option<GroupSelector>,
    source: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[vehicle]
name = "test car"

[driveline]
final_drive_ratio = 4
final_drive_efficiency = 0.95
gear_ratios = [4.0, 3.0, 2.0, 1.5, 1.2, 1.0, 0.8, 0.7]

[inertia]
output_kgm2 = 0.1
gearbox_kgm2 = 0.02
converter_kgm2 = 0.1
engine_kgm2 = 0.2

[gate]
oil_min_temperature_degC = 60

[tables]
gearbox_loss = "gb.csv"
oil_pump_loss = "pump.csv"
converter = "tc.csv"
residual_loss = "../shared/residual.csv"

[signals]
time = { column = "t", unit = "ms" }
wheelTorqueLeft = { column = "TqL", unit = "N.m" }
wheelTorqueRight = { column = "TqR", unit = "N.m" }
engineSpeed = { column = "nEng", unit = "rpm" }
turbineSpeed = { column = "nTurb", unit = "rpm" }
gearboxOutputSpeed = { column = "nOut", unit = "rad/s" }
gear = { column = "gear", unit = "1" }
oilTemperature = { column = "Toil", unit = "degC" }
lockupClosed = { column = "lu", unit = "1" }
referenceTorque = { column = "TqRef", unit = "N.m" }
"#;

    fn parse(text: &str) -> Result<Vehicle, InputError> {
        Vehicle::parse(text, Path::new("/cars/test/vehicle.toml"))
    }

    #[test]
    fn good_file_maps_to_parameters() {
        let v = parse(GOOD).expect("valid");
        assert_eq!(v.name, "test car");
        assert_eq!(v.parameters.final_drive_ratio, 4.0);
        assert_eq!(v.parameters.final_drive_efficiency, 0.95);
        assert_eq!(v.parameters.gear_ratios[2], 2.0);
        assert_eq!(v.parameters.inertia.engine_kgm2, 0.2);
        // 60 °C = 333.15 K.
        assert_eq!(v.parameters.gate.min_oil_temperature_k, 333.15);
        // Not given: the method's defaults.
        assert_eq!(v.parameters.filter.order, 2);
        assert_eq!(v.parameters.filter.cutoff_hz, 1.0);
        assert_eq!(v.parameters.gate.gear, 3);
        assert_eq!(
            v.tables.residual_loss,
            Path::new("/cars/test/../shared/residual.csv")
        );
        assert_eq!(v.signal(Input::Time).unit, Unit::Millisecond);
        assert_eq!(v.signal(Input::EngineSpeed).column, "nEng");
        assert_eq!(
            v.signal(Input::ReferenceTorque).input,
            Input::ReferenceTorque
        );
    }

    #[test]
    fn unknown_key_is_refused_with_its_line() {
        let text = GOOD.replace(
            "engine_kgm2 = 0.2",
            "engine_kgm2 = 0.2\nengine_inertia = 0.2",
        );
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("/cars/test/vehicle.toml"), "{message}");
        assert!(message.contains("engine_inertia"), "{message}");
        // The key is on line 15 of the modified text.
        assert!(message.contains("line 15"), "{message}");
    }

    #[test]
    fn wrong_unit_names_the_key_line_and_column() {
        let text = GOOD.replace(
            r#"column = "nEng", unit = "rpm""#,
            r#"column = "nEng", unit = "degC""#,
        );
        let message = parse(&text).unwrap_err().to_string();
        // `engineSpeed = …` is line 29; `engineSpeed = { ` is 16 characters,
        // `column = "nEng", ` 17 and `unit = ` 7, so `"degC"` starts at column 41.
        assert!(
            message.starts_with("/cars/test/vehicle.toml:29:41: `signals.engineSpeed.unit`"),
            "{message}"
        );
        assert!(message.contains("`rpm` or `rad/s`"), "{message}");
    }

    #[test]
    fn out_of_range_value_names_the_key() {
        let text = GOOD.replace(
            "final_drive_efficiency = 0.95",
            "final_drive_efficiency = 1.2",
        );
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.starts_with("/cars/test/vehicle.toml:7:26: `driveline.final_drive_efficiency`"),
            "{message}"
        );
        assert!(message.contains("found 1.2"), "{message}");
    }

    #[test]
    fn wrong_number_of_gear_ratios() {
        let text = GOOD.replace("0.8, 0.7]", "0.8]");
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("expected 8 ratios"), "{message}");
        assert!(message.contains("found 7"), "{message}");
    }

    #[test]
    fn missing_nomination_is_refused() {
        let text = GOOD.replace("gear = { column = \"gear\", unit = \"1\" }\n", "");
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("missing field `gear`"), "{message}");
    }

    #[test]
    fn auto_zero_window() {
        let text = GOOD.replace(
            "[gate]",
            "[wheel_sensors]\nauto_zero_window_s = [0.0, 1.5]\n\n[gate]",
        );
        assert_eq!(
            parse(&text).expect("valid").auto_zero_window_s,
            Some((0.0, 1.5))
        );
        let text = GOOD.replace(
            "[gate]",
            "[wheel_sensors]\nauto_zero_window_s = [2.0, 1.0]\n\n[gate]",
        );
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("`wheel_sensors.auto_zero_window_s`"),
            "{message}"
        );
        assert!(message.contains("start < end"), "{message}");
        let text = GOOD.replace(
            "[gate]",
            "[wheel_sensors]\noffset_left_Nm = 1.0\nauto_zero_window_s = [0, 1]\n\n[gate]",
        );
        let message = parse(&text).unwrap_err().to_string();
        assert!(message.contains("remove offset_left_Nm"), "{message}");
    }

    #[test]
    fn same_column_twice_is_refused() {
        let text = GOOD.replace(r#"column = "nTurb""#, r#"column = "nEng""#);
        let message = parse(&text).unwrap_err().to_string();
        assert!(
            message.contains("already nominated for engineSpeed"),
            "{message}"
        );
    }

    #[test]
    fn mdf_group_source_and_rate_are_optional() {
        let v = parse(GOOD).expect("valid");
        assert_eq!(v.sample_rate_hz, DEFAULT_SAMPLE_RATE_HZ);
        assert_eq!(v.signal(Input::EngineSpeed).group, None);
        let text = GOOD
            .replace(
                r#"column = "nEng", unit = "rpm""#,
                r#"column = "nEng", unit = "rpm", source = "ETKC:1""#,
            )
            .replace(
                r#"column = "nTurb", unit = "rpm""#,
                r#"column = "nEng", unit = "rpm", group = 2"#,
            )
            .replace(
                r#"column = "Toil", unit = "degC""#,
                r#"column = "Toil", unit = "degC", group = "CAN""#,
            )
            .replace("[signals]\n", "[signals]\nsample_rate_hz = 50\n");
        let v = parse(&text).expect("valid");
        assert_eq!(v.sample_rate_hz, 50.0);
        let n = v.signal(Input::EngineSpeed);
        assert_eq!(n.source.as_deref(), Some("ETKC:1"));
        // The same name twice is fine when the group tells them apart.
        assert_eq!(
            v.signal(Input::TurbineSpeed).group,
            Some(GroupSelector::Index(2))
        );
        let oil = v.signal(Input::OilTemperature).group.clone();
        assert_eq!(oil, Some(GroupSelector::Name("CAN".into())));
        let bad = GOOD.replace("[signals]\n", "[signals]\nsample_rate_hz = 0\n");
        let message = parse(&bad).unwrap_err().to_string();
        assert!(message.contains("signals.sample_rate_hz"), "{message}");
    }
}
