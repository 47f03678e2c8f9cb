//! The FMI 2.0 Co-Simulation state machine (FMI 2.0.4, section 4.2.4): which call is
//! allowed in which state, as one table beside the call names.
//!
//! Every `fmi2Error` returned by an instance moves it to [`FmiState::Error`], every
//! `fmi2Fatal` to [`FmiState::Fatal`]. In the error state the standard allows only
//! `fmi2FreeInstance`, `fmi2Reset`, `fmi2SetFMUstate` (restart from a state saved before),
//! the FMU state functions, `fmi2SetDebugLogging` and `fmi2Get…` for debugging; in the
//! fatal state only `fmi2GetTypesPlatform` and `fmi2GetVersion`. `fmi2FreeInstance` is
//! accepted in the fatal state too, so that the memory can still be released.

use crate::model::{Causality, Initial, Variability, Variable};

/// The states of an instance (`stepInProgress` does not occur: steps are synchronous).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl FmiState {
    /// Every state, in bit order.
    pub const ALL: [FmiState; 8] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepComplete,
        Self::StepFailed,
        Self::StepCanceled,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
    ];

    /// The name the standard gives the state.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initializationMode",
            Self::StepComplete => "stepComplete",
            Self::StepFailed => "stepFailed",
            Self::StepCanceled => "stepCanceled",
            Self::Terminated => "terminated",
            Self::Error => "error",
            Self::Fatal => "fatal",
        }
    }

    const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    /// The byte that stands for the state in a serialized FMU state.
    pub const fn to_byte(self) -> u8 {
        self as u8
    }

    pub fn from_byte(byte: u8) -> Option<Self> {
        Self::ALL.get(byte as usize).copied()
    }
}

/// A set of states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct States(u16);

impl States {
    pub const fn contains(self, state: FmiState) -> bool {
        self.0 & state.bit() != 0
    }

    /// The names of the states, joined by "or".
    pub fn describe(self) -> String {
        let names: Vec<&str> = FmiState::ALL
            .iter()
            .filter(|s| self.contains(**s))
            .map(|s| s.name())
            .collect();
        if names.is_empty() {
            "none".to_owned()
        } else {
            names.join(" or ")
        }
    }
}

const INST: u16 = FmiState::Instantiated.bit();
const INIT: u16 = FmiState::InitializationMode.bit();
const DONE: u16 = FmiState::StepComplete.bit();
const FAIL: u16 = FmiState::StepFailed.bit();
const CANC: u16 = FmiState::StepCanceled.bit();
const TERM: u16 = FmiState::Terminated.bit();
const ERR: u16 = FmiState::Error.bit();
const FATAL: u16 = FmiState::Fatal.bit();

/// The calls of the FMI 2.0 Co-Simulation interface that depend on the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

/// One row of the table: a call, its C name, and the states it is allowed in.
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    pub call: Call,
    pub name: &'static str,
    pub allowed: States,
}

const fn rule(call: Call, name: &'static str, allowed: u16) -> Rule {
    Rule {
        call,
        name,
        allowed: States(allowed),
    }
}

/// The state table, in the order of [`Call`] (checked by a test).
///
/// `fmi2Get…` in the step-failed, step-canceled and error states return values "for
/// debugging only" (standard, notes 7 and 8); they are allowed here as the standard allows.
/// Which variables `fmi2Set…` may change in a state is [`set_allowed`].
pub const TABLE: [Rule; 33] = [
    rule(
        Call::GetTypesPlatform,
        "fmi2GetTypesPlatform",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR | FATAL,
    ),
    rule(
        Call::GetVersion,
        "fmi2GetVersion",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR | FATAL,
    ),
    rule(
        Call::SetDebugLogging,
        "fmi2SetDebugLogging",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::FreeInstance,
        "fmi2FreeInstance",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR | FATAL,
    ),
    rule(Call::SetupExperiment, "fmi2SetupExperiment", INST),
    rule(
        Call::EnterInitializationMode,
        "fmi2EnterInitializationMode",
        INST,
    ),
    rule(
        Call::ExitInitializationMode,
        "fmi2ExitInitializationMode",
        INIT,
    ),
    rule(Call::Terminate, "fmi2Terminate", DONE | FAIL),
    rule(
        Call::Reset,
        "fmi2Reset",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::GetReal,
        "fmi2GetReal",
        INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::GetInteger,
        "fmi2GetInteger",
        INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::GetBoolean,
        "fmi2GetBoolean",
        INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::GetString,
        "fmi2GetString",
        INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(Call::SetReal, "fmi2SetReal", INST | INIT | DONE),
    rule(Call::SetInteger, "fmi2SetInteger", INST | INIT | DONE),
    rule(Call::SetBoolean, "fmi2SetBoolean", INST | INIT | DONE),
    rule(Call::SetString, "fmi2SetString", INST | INIT | DONE),
    rule(
        Call::GetFmuState,
        "fmi2GetFMUstate",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::SetFmuState,
        "fmi2SetFMUstate",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::FreeFmuState,
        "fmi2FreeFMUstate",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::SerializedFmuStateSize,
        "fmi2SerializedFMUstateSize",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::SerializeFmuState,
        "fmi2SerializeFMUstate",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::DeSerializeFmuState,
        "fmi2DeSerializeFMUstate",
        INST | INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::GetDirectionalDerivative,
        "fmi2GetDirectionalDerivative",
        INIT | DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(
        Call::SetRealInputDerivatives,
        "fmi2SetRealInputDerivatives",
        INST | INIT | DONE,
    ),
    rule(
        Call::GetRealOutputDerivatives,
        "fmi2GetRealOutputDerivatives",
        DONE | FAIL | CANC | TERM | ERR,
    ),
    rule(Call::DoStep, "fmi2DoStep", DONE),
    rule(Call::CancelStep, "fmi2CancelStep", 0),
    rule(Call::GetStatus, "fmi2GetStatus", DONE | FAIL | CANC | TERM),
    rule(
        Call::GetRealStatus,
        "fmi2GetRealStatus",
        DONE | FAIL | CANC | TERM,
    ),
    rule(
        Call::GetIntegerStatus,
        "fmi2GetIntegerStatus",
        DONE | FAIL | CANC | TERM,
    ),
    rule(
        Call::GetBooleanStatus,
        "fmi2GetBooleanStatus",
        DONE | FAIL | CANC | TERM,
    ),
    rule(
        Call::GetStringStatus,
        "fmi2GetStringStatus",
        DONE | FAIL | CANC | TERM,
    ),
];

impl Call {
    /// The row of this call.
    pub const fn rule(self) -> &'static Rule {
        &TABLE[self as usize]
    }

    /// The C function name.
    pub const fn name(self) -> &'static str {
        self.rule().name
    }

    /// `Ok` if the call is allowed in `state`, else the message to log.
    #[inline]
    pub fn check(self, state: FmiState) -> Result<(), String> {
        let rule = self.rule();
        if rule.allowed.contains(state) {
            Ok(())
        } else {
            Err(refused(rule, state))
        }
    }
}

/// The message for a call refused in `state`.
#[cold]
#[inline(never)]
fn refused(rule: &Rule, state: FmiState) -> String {
    format!(
        "{}: expected state {}, was {}",
        rule.name,
        rule.allowed.describe(),
        state.name()
    )
}

/// Whether `fmi2Set…` may change `variable` in `state` (the standard's notes 1, 3 and 6 to
/// its state table): in `instantiated` a non-constant variable with `initial` exact or
/// approx; in `initializationMode` a non-constant variable with `initial` exact, or an
/// input; in `stepComplete` an input or a tunable parameter.
pub fn set_allowed(variable: &Variable, state: FmiState) -> Result<(), String> {
    if set_permitted(variable, state) {
        Ok(())
    } else {
        Err(set_refused(variable, state))
    }
}

/// The rule of [`set_allowed`] without its message.
fn set_permitted(variable: &Variable, state: FmiState) -> bool {
    let initial = variable.effective_initial();
    let constant = variable.variability == Variability::Constant;
    let input = variable.causality == Causality::Input;
    match state {
        FmiState::Instantiated => {
            !constant && (input || matches!(initial, Some(Initial::Exact | Initial::Approx)))
        }
        FmiState::InitializationMode => !constant && (input || initial == Some(Initial::Exact)),
        FmiState::StepComplete => {
            input
                || (variable.causality == Causality::Parameter
                    && variable.variability == Variability::Tunable)
        }
        _ => false,
    }
}

/// The message of [`set_allowed`] when it refuses `variable` in `state`.
pub fn set_refused(variable: &Variable, state: FmiState) -> String {
    format!(
        "variable \"{}\" (causality {}, variability {}) cannot be set in state {}",
        variable.name,
        variable.causality.xml_name(),
        variable.variability.xml_name(),
        state.name()
    )
}

/// The states in which [`set_allowed`] lets `fmi2Set…` change `variable`: computed once per
/// variable, so that a call checks each value reference with one bit test.
pub fn settable_states(variable: &Variable) -> States {
    let bits = FmiState::ALL
        .iter()
        .filter(|state| set_permitted(variable, **state))
        .fold(0, |bits, state| bits | state.bit());
    States(bits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VarType;

    #[test]
    fn table_rows_follow_call_order() {
        for (index, rule) in TABLE.iter().enumerate() {
            assert_eq!(rule.call as usize, index, "row {index} is {}", rule.name);
        }
    }

    #[test]
    fn do_step_only_in_step_complete() {
        assert!(Call::DoStep.check(FmiState::StepComplete).is_ok());
        let message = Call::DoStep.check(FmiState::Instantiated).unwrap_err();
        assert_eq!(
            message,
            "fmi2DoStep: expected state stepComplete, was instantiated"
        );
    }

    #[test]
    fn error_state_allows_only_reset_free_and_state_restore() {
        let allowed: Vec<&str> = TABLE
            .iter()
            .filter(|r| r.allowed.contains(FmiState::Error))
            .map(|r| r.name)
            .collect();
        for name in ["fmi2FreeInstance", "fmi2Reset", "fmi2SetFMUstate"] {
            assert!(
                allowed.contains(&name),
                "{name} must be allowed after an error"
            );
        }
        for name in [
            "fmi2DoStep",
            "fmi2SetReal",
            "fmi2ExitInitializationMode",
            "fmi2Terminate",
            "fmi2EnterInitializationMode",
        ] {
            assert!(
                !allowed.contains(&name),
                "{name} must be refused after an error"
            );
        }
    }

    #[test]
    fn fatal_state_allows_only_platform_version_and_free() {
        let allowed: Vec<&str> = TABLE
            .iter()
            .filter(|r| r.allowed.contains(FmiState::Fatal))
            .map(|r| r.name)
            .collect();
        assert_eq!(
            allowed,
            ["fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2FreeInstance"]
        );
    }

    #[test]
    fn message_lists_every_allowed_state() {
        let message = Call::Terminate.check(FmiState::Instantiated).unwrap_err();
        assert_eq!(
            message,
            "fmi2Terminate: expected state stepComplete or stepFailed, was instantiated"
        );
    }

    #[test]
    fn set_rules_follow_causality_and_variability() {
        let input = Variable::real_input("u", 0, 0.0, None, "");
        let fixed = Variable::real_parameter("p", 1, 1.0, None, "");
        let tunable = Variable::new(
            "q",
            2,
            VarType::Real,
            Causality::Parameter,
            Variability::Tunable,
            "",
        );
        let output = Variable::real_output("y", 3, None, "");
        use FmiState::*;
        for state in [Instantiated, InitializationMode, StepComplete] {
            assert!(set_allowed(&input, state).is_ok());
            assert!(set_allowed(&tunable, state).is_ok());
            assert!(set_allowed(&output, state).is_err());
        }
        assert!(set_allowed(&fixed, Instantiated).is_ok());
        assert!(set_allowed(&fixed, InitializationMode).is_ok());
        let message = set_allowed(&fixed, StepComplete).unwrap_err();
        assert!(
            message.contains("\"p\"") && message.contains("stepComplete"),
            "{message}"
        );
        assert!(set_allowed(&input, Terminated).is_err());
    }

    #[test]
    fn settable_states_agree_with_set_allowed() {
        let variables = [
            Variable::real_input("u", 0, 0.0, None, ""),
            Variable::real_parameter("p", 1, 1.0, None, ""),
            Variable::new(
                "q",
                2,
                VarType::Real,
                Causality::Parameter,
                Variability::Tunable,
                "",
            ),
            Variable::real_output("y", 3, None, ""),
            Variable::new(
                "c",
                4,
                VarType::Integer,
                Causality::Output,
                Variability::Constant,
                "",
            ),
            Variable::new(
                "l",
                5,
                VarType::Real,
                Causality::Local,
                Variability::Continuous,
                "",
            )
            .with_initial(Initial::Approx),
        ];
        for variable in &variables {
            let states = settable_states(variable);
            for state in FmiState::ALL {
                assert_eq!(
                    states.contains(state),
                    set_allowed(variable, state).is_ok(),
                    "{} in {}",
                    variable.name,
                    state.name()
                );
            }
        }
        // By hand (the standard's notes 1, 3, 6): an input in the three settable states,
        // a fixed parameter before the first step only, an output never.
        assert_eq!(
            settable_states(&variables[0]).describe(),
            "instantiated or initializationMode or stepComplete"
        );
        assert_eq!(
            settable_states(&variables[1]).describe(),
            "instantiated or initializationMode"
        );
        assert_eq!(settable_states(&variables[3]).describe(), "none");
    }

    #[test]
    fn state_bytes_round_trip() {
        for state in FmiState::ALL {
            assert_eq!(FmiState::from_byte(state.to_byte()), Some(state));
        }
        assert_eq!(FmiState::from_byte(8), None);
    }
}
