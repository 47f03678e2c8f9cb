//! Raw FMI 2.0 types and the table of Co-Simulation functions, resolved once after loading.

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::path::Path;

use crate::error::ImportError;

pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type FmiString = *const c_char;
pub type FmiBoolean = c_int;
pub type FmiInteger = c_int;
pub type FmiReal = f64;
pub type ValueReference = c_uint;
pub type FmiStatus = c_int;
pub type FmiStatusKind = c_int;
pub type FmuState = *mut c_void;
pub type FmiByte = c_char;

/// `fmi2CoSimulation` of `fmi2Type`.
pub const FMI2_CO_SIMULATION: c_int = 1;

pub type CallbackLogger =
    unsafe extern "C" fn(ComponentEnvironment, FmiString, FmiStatus, FmiString, FmiString, ...);
pub type CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type StepFinished = unsafe extern "C" fn(ComponentEnvironment, FmiStatus);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<CallbackAllocateMemory>,
    pub free_memory: Option<CallbackFreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: ComponentEnvironment,
}

unsafe extern "C" {
    /// The variadic logger implemented in `csrc/logger.c`.
    pub fn crankcheck_fmi2_logger(
        env: ComponentEnvironment,
        instance_name: FmiString,
        status: FmiStatus,
        category: FmiString,
        message: FmiString,
        ...
    );
    pub fn calloc(count: usize, size: usize) -> *mut c_void;
    pub fn free(pointer: *mut c_void);
}

macro_rules! api {
    ($( $field:ident : $name:literal => fn($($arg:ty),*) $(-> $ret:ty)? ; )*) => {
        /// Every FMI 2.0 function a Co-Simulation FMU must export. All are resolved to check the
        /// library is complete; the ones the master does not call yet stay unused.
        #[allow(dead_code)]
        pub struct Api {
            $( pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )*
            /// Keeps the shared library loaded while the function pointers are in use.
            _library: libloading::Library,
            /// The FMU's temporary unpack folder, if it has one. Declared after `_library`:
            /// fields drop in order, so the folder is removed right after the library is
            /// unloaded (a loaded DLL cannot be deleted on Windows), and not before the last
            /// instance (each holds the `Api`) is gone, as an FMU may read its resources at any
            /// time.
            unpacked: Option<tempfile::TempDir>,
        }

        /// Names of all required functions, in the order of the standard's header.
        pub const REQUIRED_SYMBOLS: &[&str] = &[$($name),*];

        impl Api {
            /// Loads the library and resolves every required function; a missing one is an
            /// error naming all missing functions, before any function is called.
            pub fn load(path: &Path) -> Result<Self, ImportError> {
                // SAFETY: loading a library runs its initialisers; an FMU's shared library is
                // trusted code by the nature of FMI (the user chose to run this FMU).
                let library = unsafe { libloading::Library::new(path) }.map_err(|e| {
                    ImportError::Library { path: path.to_path_buf(), message: e.to_string() }
                })?;
                let mut missing: Vec<&'static str> = Vec::new();
                $(
                    // SAFETY: the symbol is looked up with the signature the FMI 2.0 standard
                    // (fmi2FunctionTypes.h) gives it; the pointer is copied out and only used
                    // while `_library` (stored beside it) keeps the library loaded.
                    let $field = match unsafe {
                        library.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                            concat!($name, "\0").as_bytes(),
                        )
                    } {
                        Ok(symbol) => Some(*symbol),
                        Err(_) => {
                            missing.push($name);
                            None
                        }
                    };
                )*
                match ($($field,)*) {
                    ($(Some($field),)*) => Ok(Self { $($field,)* _library: library, unpacked: None }),
                    _ => Err(ImportError::MissingSymbols { path: path.to_path_buf(), symbols: missing }),
                }
            }
        }
    };
}

impl Api {
    /// Hands the temporary folder the library was loaded from to the `Api`, to be removed when
    /// it drops (see the field's doc).
    pub fn owning_folder(mut self, folder: Option<tempfile::TempDir>) -> Self {
        self.unpacked = folder;
        self
    }
}

api! {
    get_types_platform: "fmi2GetTypesPlatform" => fn() -> *const c_char;
    get_version: "fmi2GetVersion" => fn() -> *const c_char;
    set_debug_logging: "fmi2SetDebugLogging" => fn(Component, FmiBoolean, usize, *const FmiString) -> FmiStatus;
    instantiate: "fmi2Instantiate" => fn(FmiString, c_int, FmiString, FmiString, *const CallbackFunctions, FmiBoolean, FmiBoolean) -> Component;
    free_instance: "fmi2FreeInstance" => fn(Component);
    setup_experiment: "fmi2SetupExperiment" => fn(Component, FmiBoolean, FmiReal, FmiReal, FmiBoolean, FmiReal) -> FmiStatus;
    enter_initialization_mode: "fmi2EnterInitializationMode" => fn(Component) -> FmiStatus;
    exit_initialization_mode: "fmi2ExitInitializationMode" => fn(Component) -> FmiStatus;
    terminate: "fmi2Terminate" => fn(Component) -> FmiStatus;
    reset: "fmi2Reset" => fn(Component) -> FmiStatus;
    get_real: "fmi2GetReal" => fn(Component, *const ValueReference, usize, *mut FmiReal) -> FmiStatus;
    get_integer: "fmi2GetInteger" => fn(Component, *const ValueReference, usize, *mut FmiInteger) -> FmiStatus;
    get_boolean: "fmi2GetBoolean" => fn(Component, *const ValueReference, usize, *mut FmiBoolean) -> FmiStatus;
    get_string: "fmi2GetString" => fn(Component, *const ValueReference, usize, *mut FmiString) -> FmiStatus;
    set_real: "fmi2SetReal" => fn(Component, *const ValueReference, usize, *const FmiReal) -> FmiStatus;
    set_integer: "fmi2SetInteger" => fn(Component, *const ValueReference, usize, *const FmiInteger) -> FmiStatus;
    set_boolean: "fmi2SetBoolean" => fn(Component, *const ValueReference, usize, *const FmiBoolean) -> FmiStatus;
    set_string: "fmi2SetString" => fn(Component, *const ValueReference, usize, *const FmiString) -> FmiStatus;
    get_fmu_state: "fmi2GetFMUstate" => fn(Component, *mut FmuState) -> FmiStatus;
    set_fmu_state: "fmi2SetFMUstate" => fn(Component, FmuState) -> FmiStatus;
    free_fmu_state: "fmi2FreeFMUstate" => fn(Component, *mut FmuState) -> FmiStatus;
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" => fn(Component, FmuState, *mut usize) -> FmiStatus;
    serialize_fmu_state: "fmi2SerializeFMUstate" => fn(Component, FmuState, *mut FmiByte, usize) -> FmiStatus;
    deserialize_fmu_state: "fmi2DeSerializeFMUstate" => fn(Component, *const FmiByte, usize, *mut FmuState) -> FmiStatus;
    get_directional_derivative: "fmi2GetDirectionalDerivative" => fn(Component, *const ValueReference, usize, *const ValueReference, usize, *const FmiReal, *mut FmiReal) -> FmiStatus;
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => fn(Component, *const ValueReference, usize, *const FmiInteger, *const FmiReal) -> FmiStatus;
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => fn(Component, *const ValueReference, usize, *const FmiInteger, *mut FmiReal) -> FmiStatus;
    do_step: "fmi2DoStep" => fn(Component, FmiReal, FmiReal, FmiBoolean) -> FmiStatus;
    cancel_step: "fmi2CancelStep" => fn(Component) -> FmiStatus;
    get_status: "fmi2GetStatus" => fn(Component, FmiStatusKind, *mut FmiStatus) -> FmiStatus;
    get_real_status: "fmi2GetRealStatus" => fn(Component, FmiStatusKind, *mut FmiReal) -> FmiStatus;
    get_integer_status: "fmi2GetIntegerStatus" => fn(Component, FmiStatusKind, *mut FmiInteger) -> FmiStatus;
    get_boolean_status: "fmi2GetBooleanStatus" => fn(Component, FmiStatusKind, *mut FmiBoolean) -> FmiStatus;
    get_string_status: "fmi2GetStringStatus" => fn(Component, FmiStatusKind, *mut FmiString) -> FmiStatus;
}
