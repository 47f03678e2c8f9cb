//! The generic bodies of the FMI 2.0 Co-Simulation functions. [`crate::export_fmi2!`]
//! emits the `#[unsafe(no_mangle)] extern "C"` symbols, each forwarding here with the model type.
//!
//! Each function checks its pointers, finds the instance, checks the call against the state
//! table, runs the model inside `catch_unwind` (a panic becomes `fmi2Fatal` and a log
//! message), logs every error with the function name, and moves the instance to the error
//! state on `fmi2Error` (to fatal on `fmi2Fatal`).

use crate::ffi::{self, fmi2Status};
use crate::model::{
    InstantiateContext, Logger, LoggerCallback, Model, ModelError, StepOutcome, VarType, Variable,
    to_c_string,
};
use crate::serialize::{self, SavedState};
use crate::state_machine::{Call, FmiState, States, set_refused, settable_states};
use crate::uri::resource_path;
use std::ffi::{CStr, CString, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// One FMU instance: the model and everything the layer keeps about it.
pub struct Instance<M: Model> {
    pub(crate) logger: Logger,
    pub(crate) state: FmiState,
    pub(crate) model: M,
    variables: Vec<Variable>,
    /// Per type (index `VarType as usize`): (value reference, row in `variables`), sorted;
    /// searched only when the references are too large for [`Instance::dense`].
    index: [Vec<(u32, usize)>; 4],
    /// Per type: the row in `variables` at index value reference ([`NO_ROW`]: none), when
    /// every reference is below [`DENSE_LIMIT`] (else empty), so that a call resolves each
    /// reference with one load instead of a search.
    dense: [Vec<u32>; 4],
    /// Per row of `variables`: the states in which `fmi2Set…` may change it.
    settable: Vec<States>,
    /// Per type: the last list of references `fmi2Get…` found all known ([`Checked`]).
    known: [Checked; 4],
    /// Per type: the last list `fmi2Set…` found all settable, and the state it was checked in.
    settable_in: [(Checked, FmiState); 4],
    pub(crate) time: f64,
    start_time: f64,
    /// Strings returned by the last `fmi2GetString`, kept alive until the next one.
    strings: Vec<CString>,
}

/// A list of value references checked in full before.
///
/// An importer passes the same lists step after step; comparing a list with the last one
/// checked is cheaper than looking each reference up again. Short lists are looked up
/// (comparing them would cost as much). The list grows to the longest one checked, so the
/// calls do not allocate once the lists repeat.
#[derive(Debug, Default)]
struct Checked {
    refs: Vec<u32>,
}

impl Checked {
    /// Lists shorter than this are looked up every time.
    const MIN_LEN: usize = 4;

    fn holds(&self, vr: &[u32]) -> bool {
        vr.len() >= Self::MIN_LEN && self.refs.as_slice() == vr
    }

    #[inline(always)]
    fn remember(&mut self, vr: &[u32]) {
        if vr.len() >= Self::MIN_LEN {
            self.refs.clear();
            self.refs.extend_from_slice(vr);
        }
    }
}

/// A failed call: logged by [`with_instance`], then the instance changes state.
enum Failure {
    Error(String),
    Fatal(String),
}

impl From<ModelError> for Failure {
    fn from(error: ModelError) -> Self {
        match error {
            ModelError::Fatal(message) => Failure::Fatal(message),
            other => Failure::Error(other.to_string()),
        }
    }
}

type CallResult = Result<fmi2Status, Failure>;

/// A value reference without a variable of that type in [`Instance::dense`].
const NO_ROW: u32 = u32::MAX;

/// The largest value reference (exclusive) for which the dense tables are built: at most
/// 4 × 256 KiB for a model that numbers its variables sparsely.
const DENSE_LIMIT: u32 = 1 << 16;

impl<M: Model> Instance<M> {
    fn new(model: M, logger: Logger) -> Self {
        let variables = M::variables();
        let mut index: [Vec<(u32, usize)>; 4] = Default::default();
        for (row, variable) in variables.iter().enumerate() {
            index[variable.ty as usize].push((variable.value_reference, row));
        }
        for list in &mut index {
            list.sort_unstable();
        }
        let mut dense: [Vec<u32>; 4] = Default::default();
        let small = variables
            .iter()
            .all(|variable| variable.value_reference < DENSE_LIMIT);
        if small {
            for (table, list) in dense.iter_mut().zip(&index) {
                let len = list.last().map_or(0, |(vr, _)| *vr as usize + 1);
                table.resize(len, NO_ROW);
                for (vr, row) in list {
                    // `row` < the number of variables, far below u32::MAX.
                    table[*vr as usize] = u32::try_from(*row).unwrap_or(NO_ROW);
                }
            }
        }
        let settable = variables.iter().map(settable_states).collect();
        Self {
            logger,
            state: FmiState::Instantiated,
            model,
            variables,
            index,
            dense,
            settable,
            known: Default::default(),
            settable_in: std::array::from_fn(|_| (Checked::default(), FmiState::Instantiated)),
            time: 0.0,
            start_time: 0.0,
            strings: Vec::new(),
        }
    }

    /// The row in `variables` of the `ty` variable `vr`.
    fn row(&self, ty: VarType, vr: u32) -> Option<usize> {
        let dense = &self.dense[ty as usize];
        if !dense.is_empty() || self.index[ty as usize].is_empty() {
            return match dense.get(vr as usize) {
                Some(&row) if row != NO_ROW => Some(row as usize),
                _ => None,
            };
        }
        let list = &self.index[ty as usize];
        list.binary_search_by_key(&vr, |(v, _)| *v)
            .ok()
            .map(|position| list[position].1)
    }

    fn unknown(ty: VarType, vr: u32) -> Failure {
        Failure::Error(format!(
            "value reference {vr} is not a {} variable of {}",
            ty.xml_name(),
            M::MODEL_IDENTIFIER
        ))
    }

    fn variable(&self, ty: VarType, vr: u32) -> Result<&Variable, Failure> {
        match self.row(ty, vr) {
            Some(row) => Ok(&self.variables[row]),
            None => Err(Self::unknown(ty, vr)),
        }
    }

    /// How many leading references of `vr` are `ty` variables (all: `vr.len()`).
    #[inline(always)]
    fn known_prefix(&mut self, ty: VarType, vr: &[u32]) -> usize {
        if self.known[ty as usize].holds(vr) {
            return vr.len();
        }
        let known = self.look_up_known(ty, vr);
        if known == vr.len() {
            self.known[ty as usize].remember(vr);
        }
        known
    }

    fn look_up_known(&self, ty: VarType, vr: &[u32]) -> usize {
        vr.iter()
            .position(|reference| self.row(ty, *reference).is_none())
            .unwrap_or(vr.len())
    }

    /// How many leading references of `vr` are `ty` variables that `fmi2Set…` may change
    /// in the current state (all: `vr.len()`).
    #[inline(always)]
    fn settable_prefix(&mut self, ty: VarType, vr: &[u32]) -> usize {
        let (checked, state) = &self.settable_in[ty as usize];
        if *state == self.state && checked.holds(vr) {
            return vr.len();
        }
        let settable = self.look_up_settable(ty, vr);
        if settable == vr.len() {
            let slot = &mut self.settable_in[ty as usize];
            slot.0.remember(vr);
            slot.1 = self.state;
        }
        settable
    }

    fn look_up_settable(&self, ty: VarType, vr: &[u32]) -> usize {
        vr.iter()
            .position(|reference| {
                self.row(ty, *reference)
                    .is_none_or(|row| !self.settable[row].contains(self.state))
            })
            .unwrap_or(vr.len())
    }

    fn check_set(&self, ty: VarType, vr: u32) -> Result<(), Failure> {
        let row = self.row(ty, vr).ok_or_else(|| Self::unknown(ty, vr))?;
        if self.settable[row].contains(self.state) {
            Ok(())
        } else {
            Err(Failure::Error(set_refused(
                &self.variables[row],
                self.state,
            )))
        }
    }

    fn warnings(&self, warnings: &[String]) -> fmi2Status {
        for warning in warnings {
            self.logger.warning(warning);
        }
        if warnings.is_empty() {
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Warning
        }
    }

    pub(crate) fn saved_state(&self) -> SavedState {
        SavedState {
            fmi_state: self.state,
            time: self.time,
            start_time: self.start_time,
            model: self.model.state(),
        }
    }

    fn restore(&mut self, saved: &SavedState) -> Result<(), Failure> {
        self.model.set_state(&saved.model)?;
        self.state = saved.fmi_state;
        self.time = saved.time;
        self.start_time = saved.start_time;
        Ok(())
    }
}

/// Runs `body` on the instance behind `component` if `call` is allowed in its state.
///
/// # Safety
/// `component` is NULL or a pointer returned by [`instantiate`] for the same `M` and not
/// yet freed, used by no other thread during the call.
unsafe fn with_instance<M: Model>(
    component: ffi::fmi2Component,
    call: Call,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    if component.is_null() {
        return fmi2Status::fmi2Error;
    }
    // SAFETY: by this function's contract the pointer came from `Box::into_raw` of an
    // `Instance<M>` in `instantiate` and is exclusively ours for the duration of the call.
    let instance = unsafe { &mut *component.cast::<Instance<M>>() };
    if let Err(message) = call.check(instance.state) {
        return refused(instance, &message);
    }
    let result = catch_unwind(AssertUnwindSafe(|| body(instance)));
    match result {
        Ok(Ok(status)) => status,
        failed => failure(instance, call, failed),
    }
}

/// A call refused in the instance's state: logged, and the instance goes to the error state
/// (a fatal one stays fatal).
#[cold]
#[inline(never)]
fn refused<M: Model>(instance: &mut Instance<M>, message: &str) -> fmi2Status {
    instance.logger.error(message);
    if instance.state != FmiState::Fatal {
        instance.state = FmiState::Error;
    }
    fmi2Status::fmi2Error
}

/// A call that failed or panicked: logged with the function name, and the instance goes to
/// the error or fatal state.
#[cold]
#[inline(never)]
fn failure<M: Model>(
    instance: &mut Instance<M>,
    call: Call,
    result: std::thread::Result<CallResult>,
) -> fmi2Status {
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(Failure::Error(message))) => {
            instance
                .logger
                .error(&format!("{}: {message}", call.name()));
            instance.state = FmiState::Error;
            fmi2Status::fmi2Error
        }
        Ok(Err(Failure::Fatal(message))) => {
            instance
                .logger
                .fatal(&format!("{}: {message}", call.name()));
            instance.state = FmiState::Fatal;
            fmi2Status::fmi2Fatal
        }
        Err(panic) => {
            let message = panic_message(panic.as_ref());
            instance.logger.fatal(&format!(
                "{}: internal error (panic): {message}",
                call.name()
            ));
            instance.state = FmiState::Fatal;
            fmi2Status::fmi2Fatal
        }
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(text) = panic.downcast_ref::<&str>() {
        (*text).to_owned()
    } else if let Some(text) = panic.downcast_ref::<String>() {
        text.clone()
    } else {
        "unknown panic payload".to_owned()
    }
}

/// # Safety
/// `text` is NULL or a NUL-terminated string valid for the call.
unsafe fn c_str<'a>(text: ffi::fmi2String) -> Option<&'a CStr> {
    if text.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated by the caller's contract.
        Some(unsafe { CStr::from_ptr(text) })
    }
}

/// A slice of `n` elements at `pointer`; an error naming `what` if it is NULL while `n > 0`.
///
/// # Safety
/// If non-null, `pointer` points to `n` initialized elements valid for the call.
#[inline]
unsafe fn slice<'a, T>(pointer: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(null_buffer(what, n));
    }
    // SAFETY: non-null, and the importer guarantees `n` elements (FMI calling contract).
    Ok(unsafe { std::slice::from_raw_parts(pointer, n) })
}

/// # Safety
/// If non-null, `pointer` points to `n` writable elements valid for the call.
#[inline]
unsafe fn slice_mut<'a, T>(pointer: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        return Err(null_buffer(what, n));
    }
    // SAFETY: non-null, and the importer guarantees `n` writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(pointer, n) })
}

#[cold]
#[inline(never)]
fn null_buffer(what: &str, n: usize) -> Failure {
    Failure::Error(format!("{what} is NULL but {n} values were asked for"))
}

pub fn get_types_platform() -> ffi::fmi2String {
    ffi::TYPES_PLATFORM.as_ptr()
}

pub fn get_version() -> ffi::fmi2String {
    ffi::VERSION.as_ptr()
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Every pointer is NULL or valid as FMI 2.0 requires for the call.
pub unsafe fn instantiate<M: Model>(
    instance_name: ffi::fmi2String,
    fmu_type: c_int,
    guid: ffi::fmi2String,
    resource_location: ffi::fmi2String,
    functions: *const ffi::fmi2CallbackFunctions,
    visible: ffi::fmi2Boolean,
    logging_on: ffi::fmi2Boolean,
) -> ffi::fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null; the importer passes a valid `fmi2CallbackFunctions` (FMI 2.0).
    let functions = unsafe { *functions };
    let Some(callback) = functions.logger else {
        return std::ptr::null_mut();
    };
    let callback: LoggerCallback = callback;
    // SAFETY: NULL or a NUL-terminated string from the importer.
    let name = unsafe { c_str(instance_name) };
    let name_text = name
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let logger = Logger::new(
        callback,
        functions.component_environment,
        &name_text,
        logging_on != ffi::FMI2_FALSE,
    );
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or NUL-terminated strings from the importer.
        let (guid, location) = unsafe { (c_str(guid), c_str(resource_location)) };
        instantiate_checked::<M>(name, fmu_type, guid, location, visible, logger)
    }));
    match result {
        Ok(Some(instance)) => Box::into_raw(instance).cast(),
        Ok(None) => std::ptr::null_mut(),
        Err(_) => std::ptr::null_mut(),
    }
}

fn instantiate_checked<M: Model>(
    name: Option<&CStr>,
    fmu_type: c_int,
    guid: Option<&CStr>,
    location: Option<&CStr>,
    visible: ffi::fmi2Boolean,
    logger: Logger,
) -> Option<Box<Instance<M>>> {
    let fail = |message: String| {
        logger.error(&format!("fmi2Instantiate: {message}"));
        None
    };
    let Some(name) = name.and_then(|n| n.to_str().ok()) else {
        return fail("instanceName is NULL or not UTF-8".to_owned());
    };
    if fmu_type != ffi::fmi2Type::fmi2CoSimulation as c_int {
        let requested = if fmu_type == ffi::fmi2Type::fmi2ModelExchange as c_int {
            "fmi2ModelExchange".to_owned()
        } else {
            format!("fmuType {fmu_type}")
        };
        return fail(format!(
            "{} supports Co-Simulation only (fmi2CoSimulation), {requested} was requested",
            M::MODEL_IDENTIFIER
        ));
    }
    let guid = guid.map(|g| g.to_string_lossy().into_owned());
    if guid.as_deref() != Some(M::GUID) {
        return fail(format!(
            "GUID mismatch: expected \"{}\", got {}",
            M::GUID,
            guid.map_or_else(|| "NULL".to_owned(), |g| format!("\"{g}\""))
        ));
    }
    let resources = match location.map(|l| l.to_str()) {
        None => None,
        Some(Ok("")) => None,
        Some(Ok(uri)) => match resource_path(uri) {
            Ok(path) => Some(path),
            Err(error) => return fail(error.to_string()),
        },
        Some(Err(_)) => return fail("fmuResourceLocation is not UTF-8".to_owned()),
    };
    let context = InstantiateContext {
        instance_name: name,
        resources: resources.as_deref(),
        visible: visible != ffi::FMI2_FALSE,
    };
    match M::instantiate(&context, &logger) {
        Ok(model) => Some(Box::new(Instance::new(model, logger))),
        Err(error) => fail(error.to_string()),
    }
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(component: ffi::fmi2Component) {
    if component.is_null() {
        return;
    }
    // SAFETY: the pointer came from `Box::into_raw` in `instantiate` and the importer gives
    // it up with this call (FMI 2.0), so we own it again and drop it exactly once.
    let instance = unsafe { Box::from_raw(component.cast::<Instance<M>>()) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(instance)));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`; `categories` holds `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    component: ffi::fmi2Component,
    logging_on: ffi::fmi2Boolean,
    n: usize,
    categories: *const ffi::fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::SetDebugLogging, |instance| {
            let pointers = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for &pointer in pointers {
                // SAFETY: each element is a C string by the FMI calling contract.
                let name = c_str(pointer)
                    .ok_or_else(|| Failure::Error("a category is NULL".to_owned()))?;
                names.push(name.to_string_lossy().into_owned());
            }
            instance
                .logger
                .set_debug_logging(logging_on != ffi::FMI2_FALSE, &names)
                .map_err(Failure::Error)?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn setup_experiment<M: Model>(
    component: ffi::fmi2Component,
    tolerance_defined: ffi::fmi2Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: ffi::fmi2Boolean,
    stop_time: f64,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::SetupExperiment, |instance| {
            if !start_time.is_finite() {
                return Err(Failure::Error(format!(
                    "startTime must be finite, was {start_time}"
                )));
            }
            let stop = (stop_time_defined != ffi::FMI2_FALSE).then_some(stop_time);
            if let Some(stop) = stop
                && stop < start_time
            {
                return Err(Failure::Error(format!(
                    "stopTime {stop} is before startTime {start_time}"
                )));
            }
            let tolerance = (tolerance_defined != ffi::FMI2_FALSE).then_some(tolerance);
            instance
                .model
                .setup_experiment(start_time, stop, tolerance)?;
            instance.start_time = start_time;
            instance.time = start_time;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn enter_initialization_mode<M: Model>(component: ffi::fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::EnterInitializationMode, |instance| {
            instance.model.enter_initialization_mode(&instance.logger)?;
            instance.state = FmiState::InitializationMode;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn exit_initialization_mode<M: Model>(component: ffi::fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::ExitInitializationMode, |instance| {
            let warnings = instance.model.exit_initialization_mode(&instance.logger)?;
            instance.state = FmiState::StepComplete;
            Ok(instance.warnings(&warnings))
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn terminate<M: Model>(component: ffi::fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::Terminate, |instance| {
            instance.model.terminate()?;
            instance.state = FmiState::Terminated;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2Reset`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn reset<M: Model>(component: ffi::fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::Reset, |instance| {
            instance.model.reset()?;
            instance.state = FmiState::Instantiated;
            instance.time = 0.0;
            instance.start_time = 0.0;
            instance.strings.clear();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

macro_rules! getter_setter {
    ($get:ident, $set:ident, $c_ty:ty, $ty:expr, $get_call:expr, $set_call:expr, $model_get:ident,
     $model_set:ident, $batch_get:expr, $batch_set:expr) => {
        /// `fmi2Get…` for this type.
        ///
        /// # Safety
        /// `component` is NULL or a live instance of `M`; `vr` holds `n` value references
        /// and `values` room for `n` values.
        pub unsafe fn $get<M: Model>(
            component: ffi::fmi2Component,
            vr: *const ffi::fmi2ValueReference,
            n: usize,
            values: *mut $c_ty,
        ) -> fmi2Status {
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(component, $get_call, |instance| {
                    let vr = slice(vr, n, "vr")?;
                    let values = slice_mut(values, n, "value")?;
                    // Every reference is resolved first; the values before an unknown one
                    // are still read, as if the references were read one by one.
                    let known = instance.known_prefix($ty, vr);
                    let batch_get: fn(&mut M, &[u32], &mut [$c_ty]) -> Result<(), ModelError> =
                        $batch_get;
                    batch_get(&mut instance.model, &vr[..known], &mut values[..known])?;
                    match vr.get(known) {
                        Some(unknown) => Err(Instance::<M>::unknown($ty, *unknown)),
                        None => Ok(fmi2Status::fmi2OK),
                    }
                })
            }
        }

        /// `fmi2Set…` for this type.
        ///
        /// # Safety
        /// `component` is NULL or a live instance of `M`; `vr` and `values` hold `n` elements.
        pub unsafe fn $set<M: Model>(
            component: ffi::fmi2Component,
            vr: *const ffi::fmi2ValueReference,
            n: usize,
            values: *const $c_ty,
        ) -> fmi2Status {
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(component, $set_call, |instance| {
                    let vr = slice(vr, n, "vr")?;
                    let values = slice(values, n, "value")?;
                    // Every reference is checked first; the values before a refused one are
                    // still set, as if the references were set one by one.
                    let settable = instance.settable_prefix($ty, vr);
                    let batch_set: fn(&mut M, &[u32], &[$c_ty], &Logger) -> Result<(), ModelError> =
                        $batch_set;
                    batch_set(
                        &mut instance.model,
                        &vr[..settable],
                        &values[..settable],
                        &instance.logger,
                    )?;
                    match vr.get(settable) {
                        Some(refused) => instance
                            .check_set($ty, *refused)
                            .map(|()| fmi2Status::fmi2OK),
                        None => Ok(fmi2Status::fmi2OK),
                    }
                })
            }
        }
    };
}

getter_setter!(
    get_real,
    set_real,
    ffi::fmi2Real,
    VarType::Real,
    Call::GetReal,
    Call::SetReal,
    get_reals,
    set_real,
    |model: &mut M, vr, values| model.get_reals(vr, values),
    |model: &mut M, vr, values, log| model.set_reals(vr, values, log)
);
getter_setter!(
    get_integer,
    set_integer,
    ffi::fmi2Integer,
    VarType::Integer,
    Call::GetInteger,
    Call::SetInteger,
    get_integers,
    set_integer,
    |model: &mut M, vr, values| model.get_integers(vr, values),
    |model: &mut M, vr, values: &[c_int], log| {
        for (reference, value) in vr.iter().zip(values) {
            model.set_integer(*reference, *value, log)?;
        }
        Ok(())
    }
);
getter_setter!(
    get_boolean,
    set_boolean,
    ffi::fmi2Boolean,
    VarType::Boolean,
    Call::GetBoolean,
    Call::SetBoolean,
    get_booleans,
    set_boolean,
    get_booleans_as_c::<M>,
    |model: &mut M, vr, values: &[ffi::fmi2Boolean], log| {
        for (reference, value) in vr.iter().zip(values) {
            model.set_boolean(*reference, *value != ffi::FMI2_FALSE, log)?;
        }
        Ok(())
    }
);

/// [`Model::get_booleans`] into `fmi2Boolean`s, through a buffer on the stack (no allocation).
fn get_booleans_as_c<M: Model>(
    model: &mut M,
    vr: &[u32],
    values: &mut [ffi::fmi2Boolean],
) -> Result<(), ModelError> {
    const CHUNK: usize = 16;
    let mut buffer = [false; CHUNK];
    for (vr, values) in vr.chunks(CHUNK).zip(values.chunks_mut(CHUNK)) {
        let buffer = &mut buffer[..vr.len()];
        model.get_booleans(vr, buffer)?;
        for (value, flag) in values.iter_mut().zip(buffer.iter()) {
            *value = if *flag {
                ffi::FMI2_TRUE
            } else {
                ffi::FMI2_FALSE
            };
        }
    }
    Ok(())
}

/// `fmi2GetString`: the strings stay valid until the next `fmi2GetString` of the instance.
///
/// # Safety
/// `component` is NULL or a live instance of `M`; `vr` and `values` hold `n` elements.
pub unsafe fn get_string<M: Model>(
    component: ffi::fmi2Component,
    vr: *const ffi::fmi2ValueReference,
    n: usize,
    values: *mut ffi::fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::GetString, |instance| {
            let vr = slice(vr, n, "vr")?;
            let values = slice_mut(values, n, "value")?;
            instance.strings.clear();
            for reference in vr {
                instance.variable(VarType::String, *reference)?;
                let text = instance.model.get_string(*reference)?;
                instance.strings.push(to_c_string(&text));
            }
            for (value, text) in values.iter_mut().zip(&instance.strings) {
                *value = text.as_ptr();
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SetString`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`; `vr` and `values` hold `n` elements, each
/// value a C string.
pub unsafe fn set_string<M: Model>(
    component: ffi::fmi2Component,
    vr: *const ffi::fmi2ValueReference,
    n: usize,
    values: *const ffi::fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::SetString, |instance| {
            let vr = slice(vr, n, "vr")?;
            let values = slice(values, n, "value")?;
            for (reference, &pointer) in vr.iter().zip(values) {
                instance.check_set(VarType::String, *reference)?;
                // SAFETY: a C string by the FMI calling contract.
                let text = c_str(pointer).ok_or_else(|| {
                    Failure::Error(format!("value for value reference {reference} is NULL"))
                })?;
                let text = text.to_str().map_err(|_| {
                    Failure::Error(format!(
                        "value for value reference {reference} is not UTF-8"
                    ))
                })?;
                instance
                    .model
                    .set_string(*reference, text, &instance.logger)?;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn do_step<M: Model>(
    component: ffi::fmi2Component,
    current_time: f64,
    step: f64,
    _no_set_fmu_state_prior: ffi::fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::DoStep, |instance| {
            if !(step > 0.0 && step.is_finite()) {
                return Err(Failure::Error(format!(
                    "communicationStepSize must be finite and > 0, was {step}"
                )));
            }
            let tolerance = 1e-9 * instance.time.abs().max(1.0);
            let off = (current_time - instance.time).abs();
            if off.is_nan() || off > tolerance {
                return Err(Failure::Error(format!(
                    "expected currentCommunicationPoint {}, was {current_time}",
                    instance.time
                )));
            }
            match instance
                .model
                .do_step(current_time, step, &instance.logger)?
            {
                StepOutcome::Complete => {
                    instance.time = current_time + step;
                    Ok(fmi2Status::fmi2OK)
                }
                StepOutcome::Warning(warnings) => {
                    instance.time = current_time + step;
                    Ok(instance.warnings(&warnings))
                }
                StepOutcome::Discard(message) => {
                    instance.logger.warning(&format!("fmi2DoStep: {message}"));
                    instance.state = FmiState::StepFailed;
                    Ok(fmi2Status::fmi2Discard)
                }
            }
        })
    }
}

/// An unsupported function: logs and returns `fmi2Error` (the instance goes to the error state).
///
/// # Safety
/// `component` is NULL or a live instance of `M`.
pub unsafe fn unsupported<M: Model>(component: ffi::fmi2Component, call: Call) -> fmi2Status {
    if component.is_null() {
        return fmi2Status::fmi2Error;
    }
    // SAFETY: by the contract a live instance of `M`, used by this thread only.
    let instance = unsafe { &mut *component.cast::<Instance<M>>() };
    instance.logger.error(&format!(
        "{}: not supported by {} (see its modelDescription.xml capabilities)",
        call.name(),
        M::MODEL_IDENTIFIER
    ));
    if instance.state != FmiState::Fatal {
        instance.state = FmiState::Error;
    }
    fmi2Status::fmi2Error
}

/// `fmi2GetStatus`, `fmi2GetRealStatus`, … : what a synchronous co-simulation FMU can say.
///
/// # Safety
/// `component` is NULL or a live instance of `M`; `value` is writable.
pub unsafe fn get_status<M: Model, T: Copy>(
    component: ffi::fmi2Component,
    call: Call,
    kind: ffi::fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, ffi::fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, call, |instance| {
            if value.is_null() {
                return Err(Failure::Error("value is NULL".to_owned()));
            }
            match answer(instance, kind) {
                Some(result) => {
                    // SAFETY: non-null and writable by the contract.
                    *value = result;
                    Ok(fmi2Status::fmi2OK)
                }
                None => {
                    instance.logger.warning(&format!(
                        "{}: status kind {kind} is not available (steps are synchronous)",
                        call.name()
                    ));
                    Ok(fmi2Status::fmi2Discard)
                }
            }
        })
    }
}

/// The time reached by the last successful `fmi2DoStep` (`fmi2LastSuccessfulTime`).
pub fn last_successful_time<M: Model>(
    instance: &Instance<M>,
    kind: ffi::fmi2StatusKind,
) -> Option<f64> {
    (kind == ffi::FMI2_LAST_SUCCESSFUL_TIME).then_some(instance.time)
}

/// `fmi2Terminated`: this layer's models never ask to end the simulation.
pub fn terminated<M: Model>(
    _instance: &Instance<M>,
    kind: ffi::fmi2StatusKind,
) -> Option<ffi::fmi2Boolean> {
    (kind == ffi::FMI2_TERMINATED).then_some(ffi::FMI2_FALSE)
}

/// No answer for any kind (no asynchronous steps).
pub fn no_status<M: Model, T>(_instance: &Instance<M>, _kind: ffi::fmi2StatusKind) -> Option<T> {
    None
}

/// `fmi2GetStatus`.
///
/// # Safety
/// As [`get_status`].
pub unsafe fn get_status_plain<M: Model>(
    component: ffi::fmi2Component,
    kind: ffi::fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { get_status::<M, fmi2Status>(component, Call::GetStatus, kind, value, no_status) }
}

/// `fmi2GetFMUstate`: a new state, or the one `*state` points to overwritten.
///
/// # Safety
/// `component` is NULL or a live instance of `M`; `state` is NULL or points to NULL or to
/// a state of this FMU not yet freed.
pub unsafe fn get_fmu_state<M: Model>(
    component: ffi::fmi2Component,
    state: *mut ffi::fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::GetFmuState, |instance| {
            if state.is_null() {
                return Err(Failure::Error("FMUstate is NULL".to_owned()));
            }
            let saved = instance.saved_state();
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(saved)).cast();
            } else {
                // SAFETY: a non-null state is one this FMU allocated (contract).
                *(*state).cast::<SavedState>() = saved;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// # Safety
/// `state` is NULL or a live state of this FMU.
unsafe fn saved<'a>(state: ffi::fmi2FMUstate) -> Result<&'a SavedState, Failure> {
    if state.is_null() {
        return Err(Failure::Error("FMUstate is NULL".to_owned()));
    }
    // SAFETY: non-null, allocated by `get_fmu_state` or `de_serialize_fmu_state` (contract).
    Ok(unsafe { &*state.cast::<SavedState>() })
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// As [`get_fmu_state`], `state` being a live state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(
    component: ffi::fmi2Component,
    state: ffi::fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::SetFmuState, |instance| {
            let saved = saved(state)?;
            instance.restore(saved)?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2FreeFMUstate`.
///
/// # Safety
/// As [`get_fmu_state`].
pub unsafe fn free_fmu_state<M: Model>(
    component: ffi::fmi2Component,
    state: *mut ffi::fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::FreeFmuState, |_instance| {
            if state.is_null() || (*state).is_null() {
                return Ok(fmi2Status::fmi2OK);
            }
            // SAFETY: allocated by `Box::into_raw` in this layer and given up by the importer.
            drop(Box::from_raw((*state).cast::<SavedState>()));
            *state = std::ptr::null_mut();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// As [`get_fmu_state`]; `size` writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    component: ffi::fmi2Component,
    state: ffi::fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::SerializedFmuStateSize, |_instance| {
            let saved = saved(state)?;
            if size.is_null() {
                return Err(Failure::Error("size is NULL".to_owned()));
            }
            *size = serialize::serialized_len::<M>(saved);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// As [`get_fmu_state`]; `bytes` has room for `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    component: ffi::fmi2Component,
    state: ffi::fmi2FMUstate,
    bytes: *mut ffi::fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::SerializeFmuState, |_instance| {
            let saved = saved(state)?;
            let encoded = serialize::serialize::<M>(saved);
            if encoded.len() > size {
                return Err(Failure::Error(format!(
                    "buffer of {size} bytes is too small: {} bytes needed (fmi2SerializedFMUstateSize)",
                    encoded.len()
                )));
            }
            let target = slice_mut(bytes.cast::<u8>(), encoded.len(), "serializedState")?;
            target.copy_from_slice(&encoded);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: a new state, or the one `*state` points to re-used.
///
/// # Safety
/// As [`get_fmu_state`]; `bytes` holds `size` bytes; `state` writable.
pub unsafe fn de_serialize_fmu_state<M: Model>(
    component: ffi::fmi2Component,
    bytes: *const ffi::fmi2Byte,
    size: usize,
    state: *mut ffi::fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(component, Call::DeSerializeFmuState, |_instance| {
            if state.is_null() {
                return Err(Failure::Error("FMUstate is NULL".to_owned()));
            }
            let encoded = slice(bytes.cast::<u8>(), size, "serializedState")?;
            let saved = serialize::deserialize::<M>(encoded).map_err(Failure::Error)?;
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(saved)).cast();
            } else {
                // SAFETY: a non-null state is one this FMU allocated (contract): re-used.
                *(*state).cast::<SavedState>() = saved;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Causality, Variability, Warnings};

    /// A model numbered sparsely, beyond the dense tables.
    struct Sparse;

    impl Model for Sparse {
        const MODEL_IDENTIFIER: &'static str = "Sparse";
        const GUID: &'static str = "{sparse}";

        fn variables() -> Vec<Variable> {
            vec![
                Variable::real_input("u", 5, 0.0, None, ""),
                Variable::real_output("y", 4_000_000_000, None, ""),
                Variable::new(
                    "n",
                    5,
                    VarType::Integer,
                    Causality::Output,
                    Variability::Discrete,
                    "",
                ),
            ]
        }
        fn instantiate(_: &InstantiateContext<'_>, _: &Logger) -> Result<Self, ModelError> {
            Ok(Self)
        }
        fn exit_initialization_mode(&mut self, _: &Logger) -> Result<Warnings, ModelError> {
            Ok(Vec::new())
        }
        fn do_step(&mut self, _: f64, _: f64, _: &Logger) -> Result<StepOutcome, ModelError> {
            Ok(StepOutcome::Complete)
        }
        fn reset(&mut self) -> Result<(), ModelError> {
            Ok(())
        }
        fn state(&self) -> Vec<u8> {
            Vec::new()
        }
        fn set_state(&mut self, _: &[u8]) -> Result<(), ModelError> {
            Ok(())
        }
    }

    #[test]
    fn sparse_references_are_searched_and_dense_ones_indexed() {
        let mut sparse = Instance::new(Sparse, Logger::memory("s"));
        assert!(sparse.dense.iter().all(Vec::is_empty));
        assert_eq!(sparse.row(VarType::Real, 5), Some(0));
        assert_eq!(sparse.row(VarType::Real, 4_000_000_000), Some(1));
        assert_eq!(sparse.row(VarType::Integer, 5), Some(2));
        assert_eq!(sparse.row(VarType::Real, 6), None);
        assert_eq!(sparse.row(VarType::Boolean, 5), None);
        assert_eq!(
            sparse.known_prefix(VarType::Real, &[5, 4_000_000_000, 7, 5]),
            2
        );
        // Set permission: the input in the three settable states only, the output never.
        assert!(sparse.check_set(VarType::Real, 5).is_ok());
        let Err(Failure::Error(message)) = sparse.check_set(VarType::Real, 4_000_000_000) else {
            panic!("an output must not be settable");
        };
        assert_eq!(
            message,
            "variable \"y\" (causality output, variability continuous) cannot be set in state \
             instantiated"
        );
        let Err(Failure::Error(message)) = sparse.check_set(VarType::Integer, 6) else {
            panic!("an unknown reference must be refused");
        };
        assert_eq!(
            message,
            "value reference 6 is not a Integer variable of Sparse"
        );
    }

    #[test]
    fn a_list_checked_before_is_checked_again_when_it_or_the_state_changes() {
        let mut sparse = Instance::new(Sparse, Logger::memory("s"));
        let inputs = [5, 5, 5, 5];
        // Known: the same list again, then one that differs in its last reference.
        assert_eq!(sparse.known_prefix(VarType::Real, &inputs), 4);
        assert_eq!(sparse.known_prefix(VarType::Real, &inputs), 4);
        assert_eq!(sparse.known_prefix(VarType::Real, &[5, 5, 5, 6]), 3);
        assert_eq!(sparse.known_prefix(VarType::Integer, &inputs), 4);
        assert_eq!(sparse.known_prefix(VarType::Real, &[5, 5, 5, 5, 6]), 4);
        // Settable: the input list twice in `instantiated`, refused once terminated, and an
        // output at the end of a list that was settable before.
        assert_eq!(sparse.settable_prefix(VarType::Real, &inputs), 4);
        assert_eq!(sparse.settable_prefix(VarType::Real, &inputs), 4);
        assert_eq!(
            sparse.settable_prefix(VarType::Real, &[5, 5, 5, 4_000_000_000]),
            3
        );
        sparse.state = FmiState::Terminated;
        assert_eq!(sparse.settable_prefix(VarType::Real, &inputs), 0);
        sparse.state = FmiState::StepComplete;
        assert_eq!(sparse.settable_prefix(VarType::Real, &inputs), 4);
    }
}
