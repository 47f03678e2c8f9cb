//! An FMI 2.0 Co-Simulation export layer: a model implements the safe [`Model`] trait, the
//! FMU crate expands [`export_fmi2!`], and this crate does the rest — the C ABI, the state
//! machine of the standard ([`state_machine::TABLE`]), checks of value references and of
//! what may be set when, logging through the importer's callback, FMU states and their
//! serialization ([`serialize`]), and the model's modelDescription.xml, written from its
//! variable table ([`mod@model_description`], with the units of [`units`]).
//!
//! All of the export side's `unsafe` code is in this crate ([`abi`], [`model::Logger`] and
//! the macro). There is no global mutable state: everything lives in the instance, so
//! instances are independent and can be used from different threads (one thread at a time
//! per instance, as FMI 2.0 requires).
//!
//! ```text
//! struct MyModel { /* … */ }
//! impl crankcheck_fmi2_export::Model for MyModel { /* … */ }
//! crankcheck_fmi2_export::export_fmi2!(MyModel);
//! ```

pub mod abi;
pub mod ffi;
pub mod model;
pub mod model_description;
pub mod serialize;
pub mod state_machine;
pub mod units;
pub mod uri;
#[cfg(test)]
mod xml_check;

pub use model::{
    Causality, Initial, InstantiateContext, LOG_CATEGORIES, Logger, Model, ModelError, Start,
    StepOutcome, VarType, Variability, Variable, Warnings,
};
pub use model_description::{DefaultExperiment, ModelInfo, model_description};
pub use serialize::{Reader, Writer};

/// Emits every FMI 2.0 Co-Simulation function for the model type, as `#[unsafe(no_mangle)]
/// extern "C"` symbols of the FMU's cdylib (a `#[no_mangle]` function in a dependency is not
/// reliably exported from a cdylib; expanded in the FMU crate, it is).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(non_snake_case, unused_imports, clippy::missing_safety_doc)]
        mod __fmi2_exports {
            use super::*;
            use ::std::ffi::c_int;
            use $crate::abi;
            use $crate::ffi::{
                fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate,
                fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, fmi2ValueReference,
            };
            use $crate::state_machine::Call;

            type M = $model;

            // SAFETY (every function below): the arguments come unchanged from the importer,
            // which calls with valid pointers (or NULL) as the FMI 2.0 standard requires; the
            // layer's functions check NULL and the instance's state.

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                abi::get_types_platform()
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                abi::get_version()
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                logging_on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::set_debug_logging::<M>(c, logging_on, n, categories) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: fmi2String,
                fmu_type: c_int,
                guid: fmi2String,
                resource_location: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: see above.
                unsafe {
                    abi::instantiate::<M>(
                        instance_name,
                        fmu_type,
                        guid,
                        resource_location,
                        functions,
                        visible,
                        logging_on,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: see above.
                unsafe { abi::free_instance::<M>(c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tolerance_defined: fmi2Boolean,
                tolerance: fmi2Real,
                start_time: fmi2Real,
                stop_time_defined: fmi2Boolean,
                stop_time: fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe {
                    abi::setup_experiment::<M>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start_time,
                        stop_time_defined,
                        stop_time,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::enter_initialization_mode::<M>(c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::exit_initialization_mode::<M>(c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::terminate::<M>(c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::reset::<M>(c) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::get_real::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::get_integer::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::get_boolean::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::get_string::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::set_real::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::set_integer::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::set_boolean::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::set_string::<M>(c, vr, n, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::get_fmu_state::<M>(c, state) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::set_fmu_state::<M>(c, state) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::free_fmu_state::<M>(c, state) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::serialized_fmu_state_size::<M>(c, state, size) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::serialize_fmu_state::<M>(c, state, bytes, size) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::de_serialize_fmu_state::<M>(c, bytes, size, state) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _unknown: *const fmi2ValueReference,
                _n_unknown: usize,
                _known: *const fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const fmi2Real,
                _dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::unsupported::<M>(c, Call::GetDirectionalDerivative) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::unsupported::<M>(c, Call::SetRealInputDerivatives) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::unsupported::<M>(c, Call::GetRealOutputDerivatives) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                current_communication_point: fmi2Real,
                communication_step_size: fmi2Real,
                no_set_fmu_state_prior: fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe {
                    abi::do_step::<M>(
                        c,
                        current_communication_point,
                        communication_step_size,
                        no_set_fmu_state_prior,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::unsupported::<M>(c, Call::CancelStep) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe { abi::get_status_plain::<M>(c, kind, value) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe {
                    abi::get_status::<M, fmi2Real>(
                        c,
                        Call::GetRealStatus,
                        kind,
                        value,
                        abi::last_successful_time::<M>,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe {
                    abi::get_status::<M, fmi2Integer>(
                        c,
                        Call::GetIntegerStatus,
                        kind,
                        value,
                        abi::no_status::<M, fmi2Integer>,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe {
                    abi::get_status::<M, fmi2Boolean>(
                        c,
                        Call::GetBooleanStatus,
                        kind,
                        value,
                        abi::terminated::<M>,
                    )
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: see above.
                unsafe {
                    abi::get_status::<M, fmi2String>(
                        c,
                        Call::GetStringStatus,
                        kind,
                        value,
                        abi::no_status::<M, fmi2String>,
                    )
                }
            }
        }
        pub use __fmi2_exports::*;
    };
}
