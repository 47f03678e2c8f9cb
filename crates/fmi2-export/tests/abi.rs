//! The layer through its C ABI, in-process: a small test model, `export_fmi2!`, and calls to
//! the emitted `fmi2…` functions exactly as an importer makes them.
//!
//! Test model: input `u`, parameters `k` (fixed) and `p` (tunable), output
//! `y = k·u + p + x` where `x` integrates `u` over the steps (`x += u·h` in `fmi2DoStep`).

use crankcheck_fmi2_export::ffi::{
    self, fmi2CallbackFunctions, fmi2Component, fmi2ComponentEnvironment, fmi2FMUstate, fmi2Status,
    fmi2String,
};
use crankcheck_fmi2_export::{
    InstantiateContext, Logger, Model, ModelError, Reader, StepOutcome, Variable, Warnings, Writer,
    export_fmi2,
};
use std::ffi::{CStr, CString, c_char, c_int};
use std::sync::Mutex;

const GUID: &str = "{5a1b6c43-test-model}";

struct TestModel {
    u: f64,
    k: f64,
    p: f64,
    x: f64,
    resources: String,
}

impl TestModel {
    fn start(resources: String) -> Self {
        Self {
            u: 0.0,
            k: 2.0,
            p: 0.0,
            x: 0.0,
            resources,
        }
    }
}

impl Model for TestModel {
    const MODEL_IDENTIFIER: &'static str = "TestModel";
    const GUID: &'static str = GUID;

    fn variables() -> Vec<Variable> {
        use crankcheck_fmi2_export::{Causality, Start, VarType, Variability};
        vec![
            Variable::real_input("u", 0, 0.0, None, "input"),
            Variable::real_parameter("k", 1, 2.0, None, "gain"),
            Variable::new(
                "p",
                2,
                VarType::Real,
                Causality::Parameter,
                Variability::Tunable,
                "bias",
            )
            .with_start(Start::Real(0.0)),
            Variable::real_output("y", 3, None, "k*u + p + integral of u"),
            Variable::new(
                "resourceDir",
                4,
                VarType::String,
                Causality::Output,
                Variability::Constant,
                "decoded resource directory",
            )
            .with_start(Start::String(String::new())),
        ]
    }

    fn instantiate(context: &InstantiateContext<'_>, _log: &Logger) -> Result<Self, ModelError> {
        let resources = context
            .resources
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        Ok(Self::start(resources))
    }

    fn exit_initialization_mode(&mut self, _log: &Logger) -> Result<Warnings, ModelError> {
        if self.k <= 0.0 {
            return Err(ModelError::parameter(
                "k",
                format!("must be > 0, was {}", self.k),
            ));
        }
        Ok(Vec::new())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        match vr {
            0 => Ok(self.u),
            1 => Ok(self.k),
            2 => Ok(self.p),
            3 => Ok(self.k * self.u + self.p + self.x),
            _ => Err(ModelError::UnknownValueReference(vr)),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64, _log: &Logger) -> Result<(), ModelError> {
        match vr {
            0 => self.u = value,
            1 => self.k = value,
            2 => self.p = value,
            _ => return Err(ModelError::UnknownValueReference(vr)),
        }
        Ok(())
    }

    fn get_string(&mut self, vr: u32) -> Result<String, ModelError> {
        match vr {
            4 => Ok(self.resources.clone()),
            _ => Err(ModelError::UnknownValueReference(vr)),
        }
    }

    fn do_step(&mut self, _t: f64, step: f64, _log: &Logger) -> Result<StepOutcome, ModelError> {
        if self.u == -999.0 {
            panic!("test model asked to panic");
        }
        if self.u == -1.0 {
            return Ok(StepOutcome::Warning(vec!["u is -1".to_owned()]));
        }
        self.x += self.u * step;
        Ok(StepOutcome::Complete)
    }

    fn reset(&mut self) -> Result<(), ModelError> {
        *self = Self::start(std::mem::take(&mut self.resources));
        Ok(())
    }

    fn state(&self) -> Vec<u8> {
        let mut writer = Writer::new();
        writer.f64(self.u).f64(self.k).f64(self.p).f64(self.x);
        writer.finish()
    }

    fn set_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let mut reader = Reader::new(bytes);
        let read = |r: &mut Reader<'_>, what| r.f64(what).map_err(ModelError::Other);
        self.u = read(&mut reader, "u")?;
        self.k = read(&mut reader, "k")?;
        self.p = read(&mut reader, "p")?;
        self.x = read(&mut reader, "x")?;
        reader.finish().map_err(ModelError::Other)
    }
}

export_fmi2!(TestModel);

/// Messages an instance logged: (status, category, message).
type Log = Mutex<Vec<(i32, String, String)>>;

/// The logger, written with the fixed parameters of a call with format `"%s"` and one
/// argument. On x86-64 System V (Linux) a variadic call passes the fixed arguments and the
/// first variadic pointer argument in the same registers as this non-variadic signature.
extern "C" fn record(
    environment: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: *const c_char,
) {
    // SAFETY: the layer passes valid C strings and the environment we gave it (a `Log`).
    unsafe {
        assert_eq!(CStr::from_ptr(format).to_str(), Ok("%s"));
        let log = &*environment.cast::<Log>();
        let category = CStr::from_ptr(category).to_string_lossy().into_owned();
        let message = CStr::from_ptr(message).to_string_lossy().into_owned();
        log.lock().unwrap().push((status as i32, category, message));
    }
}

fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Fixed = extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        *const c_char,
    );
    // SAFETY: see `record`: on this platform the two signatures are called identically.
    let logger = unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(record as Fixed)
    };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: (log as *const Log).cast_mut().cast(),
    }
}

fn messages(log: &Log) -> Vec<String> {
    log.lock()
        .unwrap()
        .iter()
        .map(|(_, _, m)| m.clone())
        .collect()
}

fn instantiate_with(
    log: &Log,
    functions: &fmi2CallbackFunctions,
    guid: &str,
    fmu_type: c_int,
    location: Option<&str>,
) -> fmi2Component {
    let _ = log;
    let name = CString::new("inst").unwrap();
    let guid = CString::new(guid).unwrap();
    let location = location.map(|l| CString::new(l).unwrap());
    // SAFETY: valid C strings and callbacks that outlive the instance.
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
            functions,
            ffi::FMI2_FALSE,
            ffi::FMI2_FALSE,
        )
    }
}

struct Fmu {
    c: fmi2Component,
    // Boxed so the environment pointer stays valid when `Fmu` moves.
    log: Box<Log>,
    _functions: Box<fmi2CallbackFunctions>,
}

// SAFETY: an instance is `Send` by the layer's design; the log is a Mutex.
unsafe impl Send for Fmu {}

impl Fmu {
    fn new() -> Self {
        let log: Box<Log> = Box::default();
        let functions = Box::new(callbacks(&log));
        let c = instantiate_with(
            &log,
            &functions,
            GUID,
            1,
            Some("file:///tmp/my%20fmu/resources"),
        );
        assert!(!c.is_null(), "{:?}", messages(&log));
        Self {
            c,
            log,
            _functions: functions,
        }
    }

    fn messages(&self) -> Vec<String> {
        messages(&self.log)
    }

    fn set_real(&self, vr: u32, value: f64) -> fmi2Status {
        // SAFETY: a live instance and one-element arrays.
        unsafe { fmi2SetReal(self.c, &vr, 1, &value) }
    }

    fn get_real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut value = f64::NAN;
        // SAFETY: as above.
        let status = unsafe { fmi2GetReal(self.c, &vr, 1, &mut value) };
        (status, value)
    }

    fn initialize(&self) {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2Status::fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), fmi2Status::fmi2OK);
        }
    }

    fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, h, ffi::FMI2_TRUE) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: freed once, here.
        unsafe { fmi2FreeInstance(self.c) }
    }
}

#[test]
fn version_and_platform() {
    // SAFETY: the functions return pointers to static C strings.
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str(), Ok("2.0"));
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str(),
            Ok("default")
        );
    }
}

#[test]
fn wrong_guid_model_exchange_and_missing_callbacks_give_null() {
    let log: Box<Log> = Box::default();
    let functions = callbacks(&log);
    assert!(instantiate_with(&log, &functions, "{other}", 1, None).is_null());
    let text = messages(&log).join("\n");
    assert!(
        text.contains(&format!("expected \"{GUID}\"")) && text.contains("got \"{other}\""),
        "{text}"
    );
    assert!(instantiate_with(&log, &functions, GUID, 0, None).is_null());
    assert!(messages(&log).join("\n").contains("fmi2ModelExchange"));
    let no_logger = fmi2CallbackFunctions {
        logger: None,
        ..functions
    };
    assert!(instantiate_with(&log, &no_logger, GUID, 1, None).is_null());
    let name = CString::new("x").unwrap();
    let guid = CString::new(GUID).unwrap();
    // SAFETY: valid strings; NULL functions pointer is what is tested.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(instantiate_with(&log, &functions, GUID, 1, Some("http://host/x")).is_null());
    assert!(messages(&log).join("\n").contains("not a file: URI"));
}

#[test]
fn resource_location_is_decoded() {
    let fmu = Fmu::new();
    fmu.initialize();
    let vr = 4u32;
    let mut value: fmi2String = std::ptr::null();
    // SAFETY: a live instance, one-element arrays.
    let status = unsafe { fmi2GetString(fmu.c, &vr, 1, &mut value) };
    assert_eq!(status, fmi2Status::fmi2OK);
    // SAFETY: valid until the next fmi2GetString.
    let text = unsafe { CStr::from_ptr(value) }
        .to_str()
        .unwrap()
        .to_owned();
    assert_eq!(text, "/tmp/my fmu/resources");
}

#[test]
fn a_run_computes_the_model_and_tracks_time() {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_real(1, 3.0), fmi2Status::fmi2OK);
    fmu.initialize();
    assert_eq!(fmu.set_real(0, 1.5), fmi2Status::fmi2OK);
    // y = 3·1.5 + 0 + 0
    assert_eq!(fmu.get_real(3), (fmi2Status::fmi2OK, 4.5));
    assert_eq!(fmu.step(0.0, 0.1), fmi2Status::fmi2OK);
    assert_eq!(fmu.step(0.1, 0.2), fmi2Status::fmi2OK);
    // x = 1.5·0.1 + 1.5·0.2 = 0.45; y = 4.5 + 0.45
    let (status, y) = fmu.get_real(3);
    assert_eq!(status, fmi2Status::fmi2OK);
    assert!((y - 4.95).abs() < 1e-12, "{y}");
    let mut time = 0.0;
    // SAFETY: a live instance.
    let status = unsafe { fmi2GetRealStatus(fmu.c, ffi::FMI2_LAST_SUCCESSFUL_TIME, &mut time) };
    assert_eq!(status, fmi2Status::fmi2OK);
    assert!((time - 0.3).abs() < 1e-15);
    // a wrong communication point is refused with both values in the message
    assert_eq!(fmu.step(0.5, 0.1), fmi2Status::fmi2Error);
    assert!(
        fmu.messages()
            .iter()
            .any(|m| m.contains("expected currentCommunicationPoint"))
    );
}

#[test]
fn do_step_before_initialization_is_an_error_and_only_reset_recovers() {
    let fmu = Fmu::new();
    assert_eq!(fmu.step(0.0, 0.1), fmi2Status::fmi2Error);
    assert!(
        fmu.messages()
            .contains(&"fmi2DoStep: expected state stepComplete, was instantiated".to_owned()),
        "{:?}",
        fmu.messages()
    );
    // in the error state the instance refuses what the standard forbids …
    assert_eq!(fmu.set_real(0, 1.0), fmi2Status::fmi2Error);
    // SAFETY: a live instance.
    assert_eq!(
        unsafe { fmi2EnterInitializationMode(fmu.c) },
        fmi2Status::fmi2Error
    );
    assert!(fmu.messages().iter().any(|m| m.contains("was error")));
    // … and accepts fmi2Reset, after which a run works
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, fmi2Status::fmi2OK);
    fmu.initialize();
    assert_eq!(fmu.step(0.0, 0.1), fmi2Status::fmi2OK);
}

#[test]
fn setting_a_fixed_parameter_after_initialization_is_refused() {
    let fmu = Fmu::new();
    fmu.initialize();
    assert_eq!(fmu.set_real(2, 1.0), fmi2Status::fmi2OK, "tunable p");
    assert_eq!(fmu.set_real(1, 5.0), fmi2Status::fmi2Error, "fixed k");
    let text = fmu.messages().join("\n");
    assert!(
        text.contains("\"k\"") && text.contains("stepComplete"),
        "{text}"
    );
    assert_eq!(fmu.get_real(1), (fmi2Status::fmi2OK, 2.0));
}

#[test]
fn setting_an_output_or_an_unknown_reference_is_refused() {
    let fmu = Fmu::new();
    fmu.initialize();
    assert_eq!(fmu.set_real(3, 1.0), fmi2Status::fmi2Error);
    let fmu = Fmu::new();
    fmu.initialize();
    assert_eq!(fmu.get_real(42).0, fmi2Status::fmi2Error);
    assert!(
        fmu.messages()
            .iter()
            .any(|m| m.contains("value reference 42"))
    );
}

#[test]
fn one_get_real_reads_several_references_and_stops_at_an_unknown_one() {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_real(1, 3.0), fmi2Status::fmi2OK);
    fmu.initialize();
    assert_eq!(fmu.set_real(0, 0.5), fmi2Status::fmi2OK);
    assert_eq!(fmu.set_real(2, 0.25), fmi2Status::fmi2OK);
    let vrs = [3, 0, 1, 2];
    let mut values = [f64::NAN; 4];
    // SAFETY: a live instance and four-element arrays.
    let status = unsafe { fmi2GetReal(fmu.c, vrs.as_ptr(), 4, values.as_mut_ptr()) };
    assert_eq!(status, fmi2Status::fmi2OK);
    // y = k·u + p + x = 3·0.5 + 0.25 + 0 (no step yet).
    assert_eq!(values, [1.75, 0.5, 3.0, 0.25]);

    // vr 4 is the String output: the Real before it is read, the call fails naming it.
    let vrs = [0, 4, 1];
    let mut values = [f64::NAN; 3];
    // SAFETY: as above, three elements.
    let status = unsafe { fmi2GetReal(fmu.c, vrs.as_ptr(), 3, values.as_mut_ptr()) };
    assert_eq!(status, fmi2Status::fmi2Error);
    assert_eq!(values[0], 0.5);
    assert!(values[2].is_nan());
    assert!(
        fmu.messages()
            .iter()
            .any(|m| m == "fmi2GetReal: value reference 4 is not a Real variable of TestModel"),
        "{:?}",
        fmu.messages()
    );
}

#[test]
fn one_set_real_sets_up_to_a_refused_reference_and_names_it() {
    let fmu = Fmu::new();
    fmu.initialize();
    // u (input) and p (tunable) may be set after initialization, y (output) not.
    let vrs = [0, 2, 3, 0];
    let values = [4.0, 1.5, 9.0, 8.0];
    // SAFETY: a live instance and four-element arrays.
    let status = unsafe { fmi2SetReal(fmu.c, vrs.as_ptr(), 4, values.as_ptr()) };
    assert_eq!(status, fmi2Status::fmi2Error);
    assert!(
        fmu.messages().iter().any(|m| m
            == "fmi2SetReal: variable \"y\" (causality output, variability continuous) cannot be \
                set in state stepComplete"),
        "{:?}",
        fmu.messages()
    );
    // In the error state fmi2GetReal still answers: u and p were set, the last u not.
    assert_eq!(fmu.get_real(0), (fmi2Status::fmi2OK, 4.0));
    assert_eq!(fmu.get_real(2), (fmi2Status::fmi2OK, 1.5));
}

#[test]
fn references_beyond_the_table_and_of_absent_types_are_unknown() {
    let fmu = Fmu::new();
    fmu.initialize();
    assert_eq!(fmu.get_real(70_000).0, fmi2Status::fmi2Error);
    let fmu = Fmu::new();
    fmu.initialize();
    let vr = 0u32;
    let mut value: c_int = 7;
    // SAFETY: a live instance and one-element arrays.
    let status = unsafe { fmi2GetInteger(fmu.c, &vr, 1, &mut value) };
    assert_eq!(status, fmi2Status::fmi2Error);
    assert_eq!(value, 7);
    assert!(
        fmu.messages().iter().any(
            |m| m == "fmi2GetInteger: value reference 0 is not a Integer variable of TestModel"
        ),
        "{:?}",
        fmu.messages()
    );
}

#[test]
fn bad_parameter_fails_exit_initialization_with_its_name() {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_real(1, 0.0), fmi2Status::fmi2OK);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2Status::fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2Status::fmi2Error);
    }
    let text = fmu.messages().join("\n");
    assert!(
        text.contains("fmi2ExitInitializationMode: parameter k: must be > 0, was 0"),
        "{text}"
    );
}

#[test]
fn warnings_are_logged_and_returned() {
    let fmu = Fmu::new();
    fmu.initialize();
    fmu.set_real(0, -1.0);
    assert_eq!(fmu.step(0.0, 0.1), fmi2Status::fmi2Warning);
    assert!(fmu.messages().contains(&"u is -1".to_owned()));
    assert_eq!(fmu.step(0.1, 0.1), fmi2Status::fmi2Warning, "still usable");
}

#[test]
fn a_panic_becomes_fatal_and_only_free_is_accepted() {
    let fmu = Fmu::new();
    fmu.initialize();
    fmu.set_real(0, -999.0);
    assert_eq!(fmu.step(0.0, 0.1), fmi2Status::fmi2Fatal);
    assert!(
        fmu.messages()
            .iter()
            .any(|m| m.contains("panic") && m.contains("test model asked to panic"))
    );
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, fmi2Status::fmi2Error);
    assert_eq!(fmu.get_real(3).0, fmi2Status::fmi2Error);
}

#[test]
fn unsupported_functions_log_and_return_error() {
    let fmu = Fmu::new();
    fmu.initialize();
    // SAFETY: a live instance; the arguments are not read.
    let status = unsafe { fmi2CancelStep(fmu.c) };
    assert_eq!(status, fmi2Status::fmi2Error);
    assert!(
        fmu.messages()
            .iter()
            .any(|m| m.contains("fmi2CancelStep: not supported"))
    );
}

#[test]
fn debug_logging_rejects_unknown_categories() {
    let fmu = Fmu::new();
    let good = CString::new("logAll").unwrap();
    let bad = CString::new("logNothing").unwrap();
    // SAFETY: a live instance and a one-element array of C strings.
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(fmu.c, 1, 1, &good.as_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            fmi2SetDebugLogging(fmu.c, 1, 1, &bad.as_ptr()),
            fmi2Status::fmi2Error
        );
    }
    assert!(fmu.messages().iter().any(|m| m.contains("logNothing")));
}

/// Steps the instance `n` times from `t0` with input `u = t` and returns the outputs.
fn run(fmu: &Fmu, t0: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = t0 + i as f64 * 0.01;
            fmu.set_real(0, t.sin());
            let y = fmu.get_real(3).1;
            assert_eq!(fmu.step(t, 0.01), fmi2Status::fmi2OK);
            y
        })
        .collect()
}

#[test]
fn fmu_state_get_set_and_serialize_round_trip_bit_identically() {
    let fmu = Fmu::new();
    fmu.initialize();
    run(&fmu, 0.0, 10);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instance; `state` starts NULL and is freed below.
    unsafe { assert_eq!(fmi2GetFMUstate(fmu.c, &mut state), fmi2Status::fmi2OK) };
    let first = run(&fmu, 0.1, 20);
    // restore in memory and run again
    // SAFETY: a state of this instance.
    unsafe { assert_eq!(fmi2SetFMUstate(fmu.c, state), fmi2Status::fmi2OK) };
    let again = run(&fmu, 0.1, 20);
    assert_eq!(
        first.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        again.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    // serialize, restore into a second instance, run there
    let mut size = 0usize;
    // SAFETY: as above; buffers of the announced size.
    unsafe {
        assert_eq!(
            fmi2SerializedFMUstateSize(fmu.c, state, &mut size),
            fmi2Status::fmi2OK
        );
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(
            fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size),
            fmi2Status::fmi2OK
        );
        let other = Fmu::new();
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size, &mut restored),
            fmi2Status::fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(other.c, restored), fmi2Status::fmi2OK);
        let elsewhere = run(&other, 0.1, 20);
        assert_eq!(
            first.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            elsewhere.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(fmi2FreeFMUstate(other.c, &mut restored), fmi2Status::fmi2OK);
        assert!(restored.is_null());
        // a too small buffer is refused
        assert_eq!(
            fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size - 1),
            fmi2Status::fmi2Error
        );
        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut state), fmi2Status::fmi2OK);
    }
}

/// The serialized bytes of a state of a fresh instance after `steps` steps.
fn serialized_state(steps: usize) -> Vec<c_char> {
    let fmu = Fmu::new();
    fmu.initialize();
    run(&fmu, 0.0, steps);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: a live instance; the state is freed here, the buffer has the announced size.
    unsafe {
        assert_eq!(fmi2GetFMUstate(fmu.c, &mut state), fmi2Status::fmi2OK);
        assert_eq!(
            fmi2SerializedFMUstateSize(fmu.c, state, &mut size),
            fmi2Status::fmi2OK
        );
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(
            fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size),
            fmi2Status::fmi2OK
        );
        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut state), fmi2Status::fmi2OK);
        bytes
    }
}

#[test]
fn a_serialized_state_with_any_byte_flipped_is_refused_and_never_applied() {
    let bytes = serialized_state(10);
    let fmu = Fmu::new();
    fmu.initialize();
    run(&fmu, 0.0, 3);
    let before = fmu.get_real(3);
    // An FMU state to re-use: a corrupted buffer must leave it as it was.
    let mut kept: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: a live instance; `kept` is freed at the end.
    unsafe { assert_eq!(fmi2GetFMUstate(fmu.c, &mut kept), fmi2Status::fmi2OK) };
    for position in 0..bytes.len() {
        let mut corrupted = bytes.clone();
        corrupted[position] ^= -1;
        let mut fresh: fmi2FMUstate = std::ptr::null_mut();
        let mut reused = kept;
        // SAFETY: a live instance; buffers of `corrupted.len()` bytes; `reused` is a state of
        // this instance.
        unsafe {
            assert_eq!(
                fmi2DeSerializeFMUstate(fmu.c, corrupted.as_ptr(), corrupted.len(), &mut fresh),
                fmi2Status::fmi2Error,
                "byte {position}"
            );
            assert!(fresh.is_null(), "byte {position}: a state was allocated");
            assert_eq!(
                fmi2DeSerializeFMUstate(fmu.c, corrupted.as_ptr(), corrupted.len(), &mut reused),
                fmi2Status::fmi2Error
            );
            assert_eq!(reused, kept);
        }
        let last = fmu.messages().pop().unwrap_or_default();
        let expected = match position {
            0..8 => "bad header",
            8..12 => "format version: expected 2",
            _ => "serialized state is corrupted: expected checksum 0x",
        };
        assert!(
            last.starts_with("fmi2DeSerializeFMUstate: ") && last.contains(expected),
            "byte {position}: {last}"
        );
    }
    // The kept state is intact: restoring it gives the outputs it was taken with.
    // SAFETY: a live instance (in the error state, where fmi2SetFMUstate is allowed).
    unsafe {
        assert_eq!(fmi2SetFMUstate(fmu.c, kept), fmi2Status::fmi2OK);
        assert_eq!(fmu.get_real(3), before);
        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut kept), fmi2Status::fmi2OK);
    }
}

#[test]
fn an_error_can_be_recovered_from_a_saved_state() {
    let fmu = Fmu::new();
    fmu.initialize();
    run(&fmu, 0.0, 5);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instance; state freed below.
    unsafe {
        assert_eq!(fmi2GetFMUstate(fmu.c, &mut state), fmi2Status::fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2Status::fmi2Error);
        assert_eq!(fmu.step(0.05, 0.01), fmi2Status::fmi2Error, "error state");
        assert_eq!(fmi2SetFMUstate(fmu.c, state), fmi2Status::fmi2OK);
        assert_eq!(
            fmu.step(0.05, 0.01),
            fmi2Status::fmi2OK,
            "restored to stepComplete"
        );
        assert_eq!(fmi2FreeFMUstate(fmu.c, &mut state), fmi2Status::fmi2OK);
    }
}

#[test]
fn instances_are_independent_across_threads() {
    let handles: Vec<_> = [2.0, 5.0]
        .into_iter()
        .map(|k| {
            let fmu = Fmu::new();
            std::thread::spawn(move || {
                fmu.set_real(1, k);
                fmu.initialize();
                let mut last = 0.0;
                for i in 0..1000 {
                    fmu.set_real(0, 1.0);
                    last = fmu.get_real(3).1;
                    assert_eq!(fmu.step(i as f64 * 0.001, 0.001), fmi2Status::fmi2OK);
                }
                last
            })
        })
        .collect();
    let results: Vec<f64> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    // y = k·1 + x with x = 999 steps · 0.001 before the last get
    assert!((results[0] - (2.0 + 0.999)).abs() < 1e-9, "{results:?}");
    assert!((results[1] - (5.0 + 0.999)).abs() < 1e-9, "{results:?}");
}

#[test]
fn an_instance_can_move_between_threads() {
    fn send<T: Send>() {}
    send::<crankcheck_fmi2_export::abi::Instance<TestModel>>();
    send::<Logger>();
}

/// Calls `fmi2Get{Real,Integer,Boolean,String}` (by index 0–3) with no references: only the
/// state check of the call decides its status.
fn get_status(fmu: &Fmu, which: usize) -> fmi2Status {
    let mut real = [0.0f64; 0];
    let mut integer = [0 as c_int; 0];
    let mut string: [fmi2String; 0] = [];
    let vr = [0u32; 0];
    // SAFETY: a live instance; zero-length arrays are never read or written.
    unsafe {
        match which {
            0 => fmi2GetReal(fmu.c, vr.as_ptr(), 0, real.as_mut_ptr()),
            1 => fmi2GetInteger(fmu.c, vr.as_ptr(), 0, integer.as_mut_ptr()),
            2 => fmi2GetBoolean(fmu.c, vr.as_ptr(), 0, integer.as_mut_ptr()),
            _ => fmi2GetString(fmu.c, vr.as_ptr(), 0, string.as_mut_ptr()),
        }
    }
}

/// [`get_status`] of all four getters, in order.
fn get_statuses(fmu: &Fmu) -> [fmi2Status; 4] {
    std::array::from_fn(|which| get_status(fmu, which))
}

#[test]
fn getters_are_refused_before_initialization_mode_and_allowed_after_it() {
    // FMI 2.0 (section 4.2.4): fmi2Get… is not allowed in `instantiated`; allowed in
    // initializationMode, stepComplete, stepFailed, stepCanceled, terminated and error.
    const NAMES: [&str; 4] = [
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
    ];
    for (which, name) in NAMES.iter().enumerate() {
        // A fresh instance per getter: a refused call moves it to the error state.
        let fmu = Fmu::new();
        assert_eq!(get_status(&fmu, which), fmi2Status::fmi2Error, "{name}");
        let expected = format!(
            "{name}: expected state initializationMode or stepComplete or stepFailed or \
             stepCanceled or terminated or error, was instantiated"
        );
        assert!(
            fmu.messages().contains(&expected),
            "{name}: {:?}",
            fmu.messages()
        );
    }
    // After fmi2Reset the instance is `instantiated` again: refused again.
    let fmu = Fmu::new();
    fmu.initialize();
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, fmi2Status::fmi2OK);
    assert_eq!(fmu.get_real(0).0, fmi2Status::fmi2Error);

    let ok = [fmi2Status::fmi2OK; 4];
    let fmu = Fmu::new();
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2Status::fmi2OK) };
    assert_eq!(get_statuses(&fmu), ok, "initializationMode");
    // u's start value, read in initialization mode.
    assert_eq!(fmu.get_real(0), (fmi2Status::fmi2OK, 0.0));
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2Status::fmi2OK) };
    assert_eq!(get_statuses(&fmu), ok, "stepComplete");
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi2Terminate(fmu.c), fmi2Status::fmi2OK) };
    assert_eq!(get_statuses(&fmu), ok, "terminated");
    // An error (fmi2DoStep after fmi2Terminate) leaves the getters usable for debugging.
    assert_eq!(fmu.step(0.0, 0.1), fmi2Status::fmi2Error);
    assert_eq!(get_statuses(&fmu), ok, "error");
}
