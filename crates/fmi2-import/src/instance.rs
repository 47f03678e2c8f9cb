//! A safe wrapper around one FMI 2.0 Co-Simulation instance, and the log callback.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::fmt;
use std::sync::Arc;

use crate::error::{CallError, ImportError};
use crate::ffi::{self, Api, CallbackFunctions, Component, FmiBoolean, FmiString};

/// Up to this many Booleans per call are converted on the stack, more in a kept buffer.
const SMALL_BOOLEANS: usize = 16;

/// `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// `fmi2OK` (0).
    Ok,
    /// `fmi2Warning` (1).
    Warning,
    /// `fmi2Discard` (2).
    Discard,
    /// `fmi2Error` (3).
    Error,
    /// `fmi2Fatal` (4).
    Fatal,
    /// `fmi2Pending` (5): asynchronous `fmi2DoStep`, not supported by this importer.
    Pending,
    /// Any other number an FMU returned.
    Unknown(i32),
}

impl Status {
    /// Converts a raw `fmi2Status`.
    pub fn from_raw(raw: c_int) -> Self {
        match raw {
            0 => Self::Ok,
            1 => Self::Warning,
            2 => Self::Discard,
            3 => Self::Error,
            4 => Self::Fatal,
            5 => Self::Pending,
            other => Self::Unknown(other),
        }
    }

    /// The raw `fmi2Status` number (an unknown status keeps its number).
    pub fn code(self) -> i32 {
        match self {
            Self::Ok => 0,
            Self::Warning => 1,
            Self::Discard => 2,
            Self::Error => 3,
            Self::Fatal => 4,
            Self::Pending => 5,
            Self::Unknown(n) => n,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Ok => f.write_str("fmi2OK"),
            Self::Warning => f.write_str("fmi2Warning"),
            Self::Discard => f.write_str("fmi2Discard"),
            Self::Error => f.write_str("fmi2Error"),
            Self::Fatal => f.write_str("fmi2Fatal"),
            Self::Pending => f.write_str("fmi2Pending"),
            Self::Unknown(n) => write!(f, "an unknown fmi2Status {n}"),
        }
    }
}

/// `fmi2StatusKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    /// `fmi2DoStepStatus`.
    DoStepStatus = 0,
    /// `fmi2PendingStatus`.
    PendingStatus = 1,
    /// `fmi2LastSuccessfulTime`.
    LastSuccessfulTime = 2,
    /// `fmi2Terminated`.
    Terminated = 3,
}

/// One message the FMU logged.
#[derive(Debug, Clone, Copy)]
pub struct LogRecord<'a> {
    /// Our name of the instance.
    pub instance: &'a str,
    /// Status the FMU attached.
    pub status: Status,
    /// Category the FMU attached.
    pub category: &'a str,
    /// The formatted message.
    pub message: &'a str,
}

/// Receives the FMU's log messages.
pub type Logger = Arc<dyn Fn(&LogRecord<'_>) + Send + Sync>;

/// A logger that prints `[instance] status category: message` to stderr.
pub fn stderr_logger() -> Logger {
    Arc::new(|r: &LogRecord<'_>| {
        eprintln!(
            "[{}] {} {}: {}",
            r.instance, r.status, r.category, r.message
        );
    })
}

/// What the C shim hands back to [`log_sink`]: the instance name and the logger.
struct LogTarget {
    instance: String,
    logger: Logger,
}

/// Layout shared with `struct crankcheck_log_environment` in `csrc/logger.c`.
#[repr(C)]
struct LogEnvironment {
    sink: unsafe extern "C" fn(*mut c_void, FmiString, c_int, FmiString, FmiString),
    data: *mut c_void,
}

/// Reads a possibly NULL C string lossily.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string valid for the duration of the call.
unsafe fn lossy<'a>(p: *const c_char) -> std::borrow::Cow<'a, str> {
    if p.is_null() {
        std::borrow::Cow::Borrowed("")
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(p) }.to_string_lossy()
    }
}

/// Called by the C shim with the formatted message.
unsafe extern "C" fn log_sink(
    data: *mut c_void,
    _instance_name: FmiString,
    status: c_int,
    category: FmiString,
    message: FmiString,
) {
    if data.is_null() {
        return;
    }
    // SAFETY: `data` is the `LogTarget` boxed in the `Instance`, alive until after
    // `fmi2FreeInstance` returns; the FMU only logs while the instance exists.
    let target = unsafe { &*(data as *const LogTarget) };
    // SAFETY: the FMI standard requires NUL-terminated strings (or NULL) valid during the call;
    // the message was formatted by the shim into a buffer alive during this call.
    let (category, message) = unsafe { (lossy(category), lossy(message)) };
    let record = LogRecord {
        instance: &target.instance,
        status: Status::from_raw(status),
        category: &category,
        message: &message,
    };
    // No panic may cross the C boundary.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (target.logger)(&record)));
}

/// One FMI 2.0 Co-Simulation instance. Dropping it calls `fmi2FreeInstance`
/// (unless the FMU reported `fmi2Fatal`, after which no call is allowed).
pub struct Instance {
    api: Arc<Api>,
    component: Component,
    name: String,
    fatal: bool,
    bool_scratch: Vec<FmiBoolean>,
    // Boxed so their addresses stay fixed while the FMU keeps pointers to them.
    _callbacks: Box<CallbackFunctions>,
    _environment: Box<LogEnvironment>,
    _target: Box<LogTarget>,
}

impl fmt::Debug for Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .finish()
    }
}

fn cstring(what: &'static str, value: &str) -> Result<CString, ImportError> {
    CString::new(value).map_err(|_| ImportError::NulInString {
        what,
        value: value.replace('\0', "\\0"),
    })
}

impl Instance {
    /// Calls `fmi2Instantiate` (Co-Simulation, not visible).
    pub(crate) fn instantiate(
        api: Arc<Api>,
        name: &str,
        model_name: &str,
        guid: &str,
        resource_uri: &CStr,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Self, ImportError> {
        let c_name = cstring("instance name", name)?;
        let c_guid = cstring("GUID", guid)?;
        let mut target = Box::new(LogTarget {
            instance: name.to_string(),
            logger,
        });
        let mut environment = Box::new(LogEnvironment {
            sink: log_sink,
            data: (&mut *target as *mut LogTarget).cast(),
        });
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(ffi::crankcheck_fmi2_logger),
            allocate_memory: Some(ffi::calloc),
            free_memory: Some(ffi::free),
            step_finished: None,
            component_environment: (&mut *environment as *mut LogEnvironment).cast(),
        });
        // SAFETY: all strings are NUL-terminated and live across the call; `callbacks` and the
        // environment/target it points to are boxed, owned by the returned `Instance` and so
        // outlive the component (freed in `Drop` before the boxes).
        let component = unsafe {
            (api.instantiate)(
                c_name.as_ptr(),
                ffi::FMI2_CO_SIMULATION,
                c_guid.as_ptr(),
                resource_uri.as_ptr(),
                &*callbacks,
                0,
                FmiBoolean::from(logging_on),
            )
        };
        if component.is_null() {
            return Err(ImportError::InstantiateFailed {
                instance: name.to_string(),
                model: model_name.to_string(),
                guid: guid.to_string(),
            });
        }
        Ok(Self {
            api,
            component,
            name: name.to_string(),
            fatal: false,
            bool_scratch: Vec::new(),
            _callbacks: callbacks,
            _environment: environment,
            _target: target,
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    #[inline]
    fn check(&mut self, function: &'static str, raw: c_int) -> Result<Status, CallError> {
        match Status::from_raw(raw) {
            s @ (Status::Ok | Status::Warning) => Ok(s),
            status => Err(self.failed(function, status)),
        }
    }

    /// The error of a call that returned `status` (the instance is unusable after fatal).
    #[cold]
    #[inline(never)]
    fn failed(&mut self, function: &'static str, status: Status) -> CallError {
        if status == Status::Fatal {
            self.fatal = true;
        }
        CallError {
            instance: self.name.clone(),
            function,
            status,
        }
    }

    #[inline]
    fn refuse_after_fatal(&self, function: &'static str) -> Result<(), CallError> {
        if self.fatal {
            Err(self.refused(function))
        } else {
            Ok(())
        }
    }

    #[cold]
    #[inline(never)]
    fn refused(&self, function: &'static str) -> CallError {
        CallError {
            instance: self.name.clone(),
            function,
            status: Status::Fatal,
        }
    }

    /// `fmi2SetDebugLogging` with no categories (all categories).
    pub fn set_debug_logging(&mut self, on: bool) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2SetDebugLogging")?;
        // SAFETY: `component` is a live instance of this library; zero categories with a NULL
        // array is allowed by the standard.
        let raw = unsafe {
            (self.api.set_debug_logging)(self.component, FmiBoolean::from(on), 0, std::ptr::null())
        };
        self.check("fmi2SetDebugLogging", raw)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2SetupExperiment")?;
        // SAFETY: live component; plain values.
        let raw = unsafe {
            (self.api.setup_experiment)(
                self.component,
                FmiBoolean::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                FmiBoolean::from(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", raw)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2EnterInitializationMode")?;
        // SAFETY: live component.
        let raw = unsafe { (self.api.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", raw)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2ExitInitializationMode")?;
        // SAFETY: live component.
        let raw = unsafe { (self.api.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", raw)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2Terminate")?;
        // SAFETY: live component.
        let raw = unsafe { (self.api.terminate)(self.component) };
        self.check("fmi2Terminate", raw)
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2Reset")?;
        // SAFETY: live component.
        let raw = unsafe { (self.api.reset)(self.component) };
        self.check("fmi2Reset", raw)
    }

    /// Equal lengths are a contract of the caller (like slice indexing), not user data.
    #[inline]
    fn lengths(&self, function: &'static str, a: usize, b: usize) -> Result<(), CallError> {
        if a != b {
            self.unequal_lengths(function, a, b);
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn unequal_lengths(&self, function: &'static str, a: usize, b: usize) -> ! {
        panic!(
            "{function} on \"{}\": {a} value references but {b} values",
            self.name
        )
    }

    /// `fmi2GetReal`: `values[i]` receives the value of `vrs[i]` (equal lengths required).
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2GetReal")?;
        self.lengths("fmi2GetReal", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetReal", raw)
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2SetReal")?;
        self.lengths("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetReal", raw)
    }

    /// `fmi2GetInteger` (also for Enumerations).
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2GetInteger")?;
        self.lengths("fmi2GetInteger", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.get_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetInteger", raw)
    }

    /// `fmi2SetInteger` (also for Enumerations).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2SetInteger")?;
        self.lengths("fmi2SetInteger", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetInteger", raw)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2GetBoolean")?;
        self.lengths("fmi2GetBoolean", vrs.len(), values.len())?;
        // A few flags go through the stack, more through the kept buffer.
        let mut small = [0 as FmiBoolean; SMALL_BOOLEANS];
        let buffer: &mut [FmiBoolean] = match small.get_mut(..vrs.len()) {
            Some(buffer) => buffer,
            None => {
                self.bool_scratch.clear();
                self.bool_scratch.resize(vrs.len(), 0);
                &mut self.bool_scratch
            }
        };
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.get_boolean)(self.component, vrs.as_ptr(), vrs.len(), buffer.as_mut_ptr())
        };
        for (out, &b) in values.iter_mut().zip(buffer.iter()) {
            *out = b != 0;
        }
        self.check("fmi2GetBoolean", raw)
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2SetBoolean")?;
        self.lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        let mut small = [0 as FmiBoolean; SMALL_BOOLEANS];
        let buffer: &[FmiBoolean] = match small.get_mut(..vrs.len()) {
            Some(buffer) => {
                for (flag, &b) in buffer.iter_mut().zip(values) {
                    *flag = FmiBoolean::from(b);
                }
                buffer
            }
            None => {
                self.bool_scratch.clear();
                self.bool_scratch
                    .extend(values.iter().map(|&b| FmiBoolean::from(b)));
                &self.bool_scratch
            }
        };
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.set_boolean)(self.component, vrs.as_ptr(), vrs.len(), buffer.as_ptr())
        };
        self.check("fmi2SetBoolean", raw)
    }

    /// `fmi2GetString`; the strings are copied before returning.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, CallError> {
        self.refuse_after_fatal("fmi2GetString")?;
        let mut pointers: Vec<FmiString> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both buffers hold `vrs.len()` elements and outlive the call.
        let raw = unsafe {
            (self.api.get_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_mut_ptr(),
            )
        };
        self.check("fmi2GetString", raw)?;
        // SAFETY: the FMU returns NUL-terminated strings valid until its next call; they are
        // copied right here.
        Ok(pointers
            .iter()
            .map(|&p| unsafe { lossy(p) }.into_owned())
            .collect())
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<Status, ImportError> {
        self.refuse_after_fatal("fmi2SetString")?;
        self.lengths("fmi2SetString", vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| cstring("String value", v))
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<FmiString> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `pointers` holds `vrs.len()` NUL-terminated strings owned by `owned`, alive
        // across the call (the FMU copies them).
        let raw = unsafe {
            (self.api.set_string)(self.component, vrs.as_ptr(), vrs.len(), pointers.as_ptr())
        };
        Ok(self.check("fmi2SetString", raw)?)
    }

    /// `fmi2DoStep(currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint = true)`.
    pub fn do_step(&mut self, current: f64, step: f64) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2DoStep")?;
        // SAFETY: live component; plain values.
        let raw = unsafe { (self.api.do_step)(self.component, current, step, 1) };
        self.check("fmi2DoStep", raw)
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&mut self) -> Result<Status, CallError> {
        self.refuse_after_fatal("fmi2CancelStep")?;
        // SAFETY: live component.
        let raw = unsafe { (self.api.cancel_step)(self.component) };
        self.check("fmi2CancelStep", raw)
    }

    /// `fmi2GetRealStatus` (e.g. `fmi2LastSuccessfulTime` after `fmi2Discard`).
    pub fn get_real_status(&mut self, kind: StatusKind) -> Result<f64, CallError> {
        self.refuse_after_fatal("fmi2GetRealStatus")?;
        let mut value = 0.0;
        // SAFETY: live component; `value` outlives the call.
        let raw = unsafe { (self.api.get_real_status)(self.component, kind as c_int, &mut value) };
        self.check("fmi2GetRealStatus", raw)?;
        Ok(value)
    }

    /// `fmi2GetBooleanStatus` (e.g. `fmi2Terminated` after `fmi2Discard`).
    pub fn get_boolean_status(&mut self, kind: StatusKind) -> Result<bool, CallError> {
        self.refuse_after_fatal("fmi2GetBooleanStatus")?;
        let mut value: FmiBoolean = 0;
        // SAFETY: live component; `value` outlives the call.
        let raw =
            unsafe { (self.api.get_boolean_status)(self.component, kind as c_int, &mut value) };
        self.check("fmi2GetBooleanStatus", raw)?;
        Ok(value != 0)
    }

    /// `fmi2GetTypesPlatform` of the library (normally `default`).
    pub fn types_platform(&self) -> String {
        // SAFETY: returns a static NUL-terminated string (or NULL, handled by `lossy`).
        unsafe { lossy((self.api.get_types_platform)()) }.into_owned()
    }

    /// `fmi2GetVersion` of the library (normally `2.0`).
    pub fn version(&self) -> String {
        // SAFETY: returns a static NUL-terminated string (or NULL, handled by `lossy`).
        unsafe { lossy((self.api.get_version)()) }.into_owned()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.fatal {
            // SAFETY: `component` came from `fmi2Instantiate` of this library and is freed
            // exactly once; the callback boxes are dropped only after this call returns.
            unsafe { (self.api.free_instance)(self.component) };
        }
    }
}
