//! The safe side of the layer: what a model implements ([`Model`]), its variable table
//! ([`Variable`]) and the logger it writes to ([`Logger`]).

use crate::ffi;
use std::ffi::CString;
use std::path::Path;

/// The type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    /// The element name in modelDescription.xml.
    pub const fn xml_name(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
        }
    }
}

/// `causality` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    pub const fn xml_name(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Independent => "independent",
        }
    }
}

/// `variability` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub const fn xml_name(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

/// `initial` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub const fn xml_name(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Approx => "approx",
            Self::Calculated => "calculated",
        }
    }
}

/// A start value.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// One row of a model's variable table: everything modelDescription.xml says about a
/// scalar variable. The XML is written from it ([`mod@crate::model_description`]) and the layer
/// refuses forbidden `fmi2Set…` calls by it.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// `None`: the attribute is absent (its default follows from causality/variability).
    pub initial: Option<Initial>,
    pub start: Option<Start>,
    pub unit: Option<String>,
    /// `displayUnit`: one of the display units of `unit` ([`crate::units`]).
    pub display_unit: Option<String>,
    /// Of an output: the value references of the inputs it depends on directly (its
    /// ModelStructure `dependencies`; empty: none). `None`: not declared (the attribute is
    /// absent, which means it may depend on every input).
    pub dependencies: Option<Vec<u32>>,
    pub description: String,
}

impl Variable {
    /// A variable without start value, unit or `initial`; refine it with the builder methods.
    pub fn new(
        name: impl Into<String>,
        value_reference: u32,
        ty: VarType,
        causality: Causality,
        variability: Variability,
        description: impl Into<String>,
    ) -> Self {
        Self {
            name: name.into(),
            value_reference,
            ty,
            causality,
            variability,
            initial: None,
            start: None,
            unit: None,
            display_unit: None,
            dependencies: None,
            description: description.into(),
        }
    }

    /// A Real input (continuous) with a start value.
    pub fn real_input(
        name: &str,
        vr: u32,
        start: f64,
        unit: Option<&str>,
        description: &str,
    ) -> Self {
        Self::new(
            name,
            vr,
            VarType::Real,
            Causality::Input,
            Variability::Continuous,
            description,
        )
        .with_start(Start::Real(start))
        .with_unit(unit)
    }

    /// A Real output (continuous, initial calculated by default).
    pub fn real_output(name: &str, vr: u32, unit: Option<&str>, description: &str) -> Self {
        Self::new(
            name,
            vr,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
            description,
        )
        .with_unit(unit)
    }

    /// A fixed Real parameter.
    pub fn real_parameter(
        name: &str,
        vr: u32,
        start: f64,
        unit: Option<&str>,
        description: &str,
    ) -> Self {
        Self::new(
            name,
            vr,
            VarType::Real,
            Causality::Parameter,
            Variability::Fixed,
            description,
        )
        .with_start(Start::Real(start))
        .with_unit(unit)
    }

    /// A fixed Integer parameter.
    pub fn integer_parameter(name: &str, vr: u32, start: i32, description: &str) -> Self {
        Self::new(
            name,
            vr,
            VarType::Integer,
            Causality::Parameter,
            Variability::Fixed,
            description,
        )
        .with_start(Start::Integer(start))
    }

    /// A fixed Boolean parameter.
    pub fn boolean_parameter(name: &str, vr: u32, start: bool, description: &str) -> Self {
        Self::new(
            name,
            vr,
            VarType::Boolean,
            Causality::Parameter,
            Variability::Fixed,
            description,
        )
        .with_start(Start::Boolean(start))
    }

    /// A fixed String parameter.
    pub fn string_parameter(name: &str, vr: u32, start: &str, description: &str) -> Self {
        Self::new(
            name,
            vr,
            VarType::String,
            Causality::Parameter,
            Variability::Fixed,
            description,
        )
        .with_start(Start::String(start.to_owned()))
    }

    pub fn with_start(mut self, start: Start) -> Self {
        self.start = Some(start);
        self
    }

    pub fn with_unit(mut self, unit: Option<&str>) -> Self {
        self.unit = unit.map(str::to_owned);
        self
    }

    pub fn with_initial(mut self, initial: Initial) -> Self {
        self.initial = Some(initial);
        self
    }

    pub fn with_display_unit(mut self, display_unit: Option<&str>) -> Self {
        self.display_unit = display_unit.map(str::to_owned);
        self
    }

    /// Declares the inputs (by value reference) an output depends on directly.
    pub fn with_dependencies(mut self, inputs: &[u32]) -> Self {
        self.dependencies = Some(inputs.to_vec());
        self
    }

    /// The effective `initial` (FMI 2.0 Table of section 2.2.7), `None` where it is not defined.
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        use Causality as C;
        use Variability as V;
        match (self.causality, self.variability) {
            (C::Parameter, V::Fixed | V::Tunable) => Some(Initial::Exact),
            (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(Initial::Calculated),
            (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
            (C::Output | C::Local, _) => Some(Initial::Calculated),
            _ => None,
        }
    }
}

/// An error of a model call; the layer logs it and returns `fmi2Error` (or `fmi2Fatal`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter value is not acceptable.
    #[error("parameter {name}: {message}")]
    Parameter { name: String, message: String },
    /// A resource file could not be used.
    #[error("resource {path}: {message}")]
    Resource { path: String, message: String },
    /// A value reference the model does not have for that type.
    #[error("unknown value reference {0}")]
    UnknownValueReference(u32),
    /// Any other error: the instance goes to the error state.
    #[error("{0}")]
    Other(String),
    /// The instance cannot be used any more (`fmi2Fatal`).
    #[error("fatal: {0}")]
    Fatal(String),
}

impl ModelError {
    pub fn parameter(name: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Parameter {
            name: name.into(),
            message: message.into(),
        }
    }

    pub fn other(message: impl Into<String>) -> Self {
        Self::Other(message.into())
    }
}

/// Messages of a call that succeeded with warnings (`fmi2Warning`); empty means `fmi2OK`.
pub type Warnings = Vec<String>;

/// The result of a successful [`Model::do_step`].
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// The step was done.
    Complete,
    /// The step was done; the messages are logged and `fmi2Warning` is returned.
    Warning(Warnings),
    /// The step was not done; the master may retry a smaller one (`fmi2Discard`).
    Discard(String),
}

/// Log categories the layer knows (and modelDescription.xml declares).
pub const LOG_CATEGORIES: [&str; 5] = [
    "logEvents",
    "logStatusWarning",
    "logStatusError",
    "logStatusFatal",
    "logAll",
];

/// What each of [`LOG_CATEGORIES`] holds (their descriptions in modelDescription.xml).
pub const LOG_CATEGORY_DESCRIPTIONS: [&str; 5] = [
    "Informational messages (only while debug logging is on)",
    "Warnings (always logged)",
    "Errors, with the function, the expected and the actual value (always logged)",
    "Fatal errors (always logged)",
    "All of the above",
];

/// The importer's logger of one instance.
///
/// Errors, fatal errors and warnings are always passed on; informational messages only
/// while debug logging is on (`fmi2SetDebugLogging`) for `logEvents` or `logAll`.
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    pub(crate) logging_on: bool,
    pub(crate) categories: [bool; LOG_CATEGORIES.len()],
}

/// The importer's C logger callback.
pub(crate) type LoggerCallback = unsafe extern "C" fn(
    ffi::fmi2ComponentEnvironment,
    ffi::fmi2String,
    ffi::fmi2Status,
    ffi::fmi2String,
    ffi::fmi2String,
    ...
);

/// Where messages go.
enum Sink {
    /// The importer's callback with its environment pointer.
    Importer {
        callback: LoggerCallback,
        environment: ffi::fmi2ComponentEnvironment,
    },
    /// Kept in memory (tests of a model without an importer).
    Memory(std::sync::Mutex<Vec<(ffi::fmi2Status, String)>>),
}

// SAFETY: the environment pointer is opaque to the layer: it is only handed back to the
// importer's own logger, which the FMI standard allows to be called from whichever thread is
// currently calling into the instance. The instance (and its logger) is used by one thread
// at a time, as FMI 2.0 requires of the importer.
unsafe impl Send for Logger {}

impl std::fmt::Debug for Logger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger")
            .field("instance_name", &self.instance_name)
            .field("logging_on", &self.logging_on)
            .finish()
    }
}

impl Logger {
    pub(crate) fn new(
        callback: LoggerCallback,
        environment: ffi::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self {
            sink: Sink::Importer {
                callback,
                environment,
            },
            instance_name: to_c_string(instance_name),
            logging_on,
            categories: [logging_on; LOG_CATEGORIES.len()],
        }
    }

    /// A logger that keeps every message (also informational ones) in memory, for testing a
    /// model without an importer; read them with [`Logger::messages`].
    pub fn memory(instance_name: &str) -> Self {
        Self {
            sink: Sink::Memory(std::sync::Mutex::new(Vec::new())),
            instance_name: to_c_string(instance_name),
            logging_on: true,
            categories: [true; LOG_CATEGORIES.len()],
        }
    }

    /// The messages of a [`Logger::memory`] logger (empty for an importer's logger).
    pub fn messages(&self) -> Vec<(ffi::fmi2Status, String)> {
        match &self.sink {
            Sink::Memory(messages) => messages
                .lock()
                .map(|m| m.clone())
                .unwrap_or_else(|poisoned| poisoned.into_inner().clone()),
            Sink::Importer { .. } => Vec::new(),
        }
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// An informational message (`logEvents`), passed on only while debug logging is on.
    pub fn info(&self, message: &str) {
        if self.logging_on && (self.categories[0] || self.categories[4]) {
            self.emit(ffi::fmi2Status::fmi2OK, "logEvents", message);
        }
    }

    /// A warning (`logStatusWarning`).
    pub fn warning(&self, message: &str) {
        self.emit(ffi::fmi2Status::fmi2Warning, "logStatusWarning", message);
    }

    /// An error (`logStatusError`).
    pub fn error(&self, message: &str) {
        self.emit(ffi::fmi2Status::fmi2Error, "logStatusError", message);
    }

    /// A fatal error (`logStatusFatal`).
    pub fn fatal(&self, message: &str) {
        self.emit(ffi::fmi2Status::fmi2Fatal, "logStatusFatal", message);
    }

    fn emit(&self, status: ffi::fmi2Status, category: &str, message: &str) {
        let (callback, environment) = match &self.sink {
            Sink::Importer {
                callback,
                environment,
            } => (*callback, *environment),
            Sink::Memory(messages) => {
                let mut messages = messages.lock().unwrap_or_else(|p| p.into_inner());
                messages.push((status, message.to_owned()));
                return;
            }
        };
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: the callback is the non-null logger the importer passed to
        // fmi2Instantiate; every pointer handed to it is a valid NUL-terminated string that
        // lives until the call returns, and the format is the literal "%s" with exactly one
        // string argument, so no user text is ever interpreted as a format.
        unsafe {
            callback(
                environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }

    /// Sets debug logging as `fmi2SetDebugLogging` asks; an unknown category is an error.
    pub(crate) fn set_debug_logging(
        &mut self,
        on: bool,
        categories: &[String],
    ) -> Result<(), String> {
        self.logging_on = on;
        if categories.is_empty() {
            self.categories = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for name in categories {
            match LOG_CATEGORIES.iter().position(|c| c == name) {
                Some(index) => self.categories[index] = on,
                None => {
                    return Err(format!(
                        "unknown log category \"{name}\" (known: {})",
                        LOG_CATEGORIES.join(", ")
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A C string of `text`; interior NUL bytes (impossible in a C string) are shown as `\0`.
pub(crate) fn to_c_string(text: &str) -> CString {
    CString::new(text).unwrap_or_else(|_| {
        let escaped = text.replace('\0', "\\0");
        CString::new(escaped).unwrap_or_default()
    })
}

/// What `fmi2Instantiate` hands to [`Model::instantiate`].
#[derive(Debug, Clone)]
pub struct InstantiateContext<'a> {
    /// The instance name.
    pub instance_name: &'a str,
    /// The FMU's `resources/` directory, decoded from `fmuResourceLocation` (`None` when the
    /// importer passed none).
    pub resources: Option<&'a Path>,
    /// `visible` as passed to `fmi2Instantiate`.
    pub visible: bool,
}

/// A Co-Simulation model, written safely: `Result` inside, C status codes only at the edge.
///
/// The layer owns the FMI state machine, the checks of value references against
/// [`Model::variables`] and of `fmi2Set…` against causality and variability, time,
/// logging and the FMU state handling; a model only sees legal calls.
pub trait Model: Sized + Send + 'static {
    /// `modelIdentifier` of the CoSimulation element.
    const MODEL_IDENTIFIER: &'static str;
    /// `guid` of modelDescription.xml.
    const GUID: &'static str;

    /// The variable table: every scalar variable of modelDescription.xml, in its order.
    fn variables() -> Vec<Variable>;

    /// Creates an instance with the start values of every variable.
    fn instantiate(context: &InstantiateContext<'_>, log: &Logger) -> Result<Self, ModelError>;

    /// `fmi2SetupExperiment`.
    fn setup_experiment(
        &mut self,
        _start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self, _log: &Logger) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: validate parameters (name the bad one in the error),
    /// prepare for the first step.
    fn exit_initialization_mode(&mut self, log: &Logger) -> Result<Warnings, ModelError>;

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    fn set_real(&mut self, vr: u32, _value: f64, _log: &Logger) -> Result<(), ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    fn set_integer(&mut self, vr: u32, _value: i32, _log: &Logger) -> Result<(), ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    fn set_boolean(&mut self, vr: u32, _value: bool, _log: &Logger) -> Result<(), ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }
    fn get_string(&mut self, vr: u32) -> Result<String, ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }

    /// `fmi2GetReal` of several variables at once: `values[i]` of `vrs[i]`. The layer calls
    /// it once per `fmi2GetReal`, with references it has checked against
    /// [`Model::variables`]. The default asks [`Model::get_real`] for each in turn; a model
    /// that computes its outputs together may override it to compute them once.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError> {
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self.get_real(*vr)?;
        }
        Ok(())
    }

    /// `fmi2SetReal` of several variables at once: `vrs[i]` to `values[i]`, in order. The
    /// layer calls it once per `fmi2SetReal`, with references it has checked against
    /// [`Model::variables`] and the state. The default calls [`Model::set_real`] for each.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64], log: &Logger) -> Result<(), ModelError> {
        for (vr, value) in vrs.iter().zip(values) {
            self.set_real(*vr, *value, log)?;
        }
        Ok(())
    }

    /// `fmi2GetInteger` of several variables at once, as [`Model::get_reals`].
    fn get_integers(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ModelError> {
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self.get_integer(*vr)?;
        }
        Ok(())
    }

    /// `fmi2GetBoolean` of several variables at once, as [`Model::get_reals`].
    fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), ModelError> {
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self.get_boolean(*vr)?;
        }
        Ok(())
    }
    fn set_string(&mut self, vr: u32, _value: &str, _log: &Logger) -> Result<(), ModelError> {
        Err(ModelError::UnknownValueReference(vr))
    }

    /// Advances from `current_time` by `step` (> 0); for a model with direct feedthrough
    /// this commits the sample whose inputs were set at `current_time`.
    fn do_step(
        &mut self,
        current_time: f64,
        step: f64,
        log: &Logger,
    ) -> Result<StepOutcome, ModelError>;

    /// `fmi2Terminate`.
    fn terminate(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2Reset`: back to the state right after instantiation (start values).
    fn reset(&mut self) -> Result<(), ModelError>;

    /// Every bit of the model's state (parameters, inputs, memories) as bytes.
    fn state(&self) -> Vec<u8>;

    /// Restores a state written by [`Model::state`].
    fn set_state(&mut self, bytes: &[u8]) -> Result<(), ModelError>;
}
