//! What the master is given (the system, the run's settings) and what it reports.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crankcheck_fmi2_import::{CallError, FmuSource, ImportError, Logger};

use crate::input::InputTable;
use crate::ssp::{
    Connector, ConnectorKind, Origin, Parameter, SystemConnection, SystemDescription,
};

/// Coupling algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// All components step from the outputs of the previous communication point.
    Jacobi,
    /// Components step one after another in connection order, each using the newest outputs.
    GaussSeidel,
}

impl Algorithm {
    /// Every algorithm with its command-line name and a one-line description.
    pub const ALL: [(Algorithm, &'static str, &'static str); 2] = [
        (
            Algorithm::Jacobi,
            "jacobi",
            "All components step from the outputs of the previous communication point",
        ),
        (
            Algorithm::GaussSeidel,
            "gauss-seidel",
            "Components step one after another in connection order, each using the newest outputs",
        ),
    ];

    /// The command-line name (`jacobi`, `gauss-seidel`).
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Jacobi => "jacobi",
            Algorithm::GaussSeidel => "gauss-seidel",
        }
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;

    /// Reads a command-line name: `jacobi` or `gauss-seidel`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Algorithm::ALL
            .iter()
            .find(|(_, name, _)| *name == text)
            .map(|(algorithm, _, _)| *algorithm)
            .ok_or_else(|| {
                format!("unknown algorithm \"{text}\" (expected jacobi or gauss-seidel)")
            })
    }
}

/// Errors that stop a run before it starts (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    /// Loading or instantiating a component's FMU failed.
    #[error("component \"{component}\": {source}")]
    Import {
        /// Component name.
        component: String,
        /// The cause.
        source: ImportError,
    },
    /// A call during initialization returned `fmi2Discard`/`fmi2Error`/`fmi2Fatal`.
    #[error("initialization: {0}")]
    Initialization(CallError),
    /// A variable named in the system, the input files or `--record` is wrong.
    #[error("{origin}: {message}")]
    Variable {
        /// Where it was named.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// Start, stop or step are unusable.
    #[error("experiment: {0}")]
    Experiment(String),
    /// The caller cancelled the run (SIGINT/SIGTERM) before the first step.
    #[error("cancelled before the first step")]
    Cancelled,
    /// Writing the output failed.
    #[error("{path}: {source}")]
    Output {
        /// The output file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// One component to run.
#[derive(Debug, Clone)]
pub struct ComponentSpec {
    /// Instance name (column prefix).
    pub name: String,
    /// The `.fmu` file or unpacked folder, or an `.fmu` packed in an `.ssp`.
    pub fmu: FmuSource,
    /// Parameter bindings.
    pub parameters: Vec<Parameter>,
    /// Connectors declared in the system description (checked against the FMU).
    pub connectors: Vec<Connector>,
    /// Where the component was declared (for errors).
    pub origin: Origin,
}

/// A connection `end = factor · start + offset`.
#[derive(Debug, Clone)]
pub struct ConnectionSpec {
    /// Source component.
    pub start_element: String,
    /// Source variable.
    pub start_connector: String,
    /// Destination component.
    pub end_element: String,
    /// Destination variable.
    pub end_connector: String,
    /// Factor.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
    /// Where it was declared (for errors).
    pub origin: String,
}

/// The system to run.
#[derive(Debug, Clone)]
pub struct SystemSpec {
    /// Components in declaration order.
    pub components: Vec<ComponentSpec>,
    /// Connections.
    pub connections: Vec<ConnectionSpec>,
    /// Component inputs fed by the system's own input connectors.
    pub system_inputs: Vec<SystemPortSpec>,
    /// Component outputs shown as the system's own output connectors.
    pub system_outputs: Vec<SystemPortSpec>,
    /// True for a single FMU run: input columns and `--record` may then use plain variable names.
    pub single_fmu: bool,
}

/// A system connector and the component variable it is connected to.
///
/// A system input feeds the component input `factor · value + offset`, its value coming from a CSV
/// input column named like the connector (0 when no file has one, as in `fmpy.ssp`); a system
/// output is recorded as a column named like the connector.
#[derive(Debug, Clone)]
pub struct SystemPortSpec {
    /// The system connector's name.
    pub name: String,
    /// Component.
    pub element: String,
    /// Component variable.
    pub connector: String,
    /// Factor (inputs).
    pub factor: f64,
    /// Offset (inputs).
    pub offset: f64,
    /// Where the connection was declared.
    pub origin: String,
}

impl SystemPortSpec {
    fn from_ssp(c: &SystemConnection) -> Self {
        Self {
            name: c.system_connector.clone(),
            element: c.element.clone(),
            connector: c.connector.clone(),
            factor: c.factor,
            offset: c.offset,
            origin: c.origin.to_string(),
        }
    }
}

impl SystemSpec {
    /// From an SSP system description.
    pub fn from_ssp(ssd: &SystemDescription) -> Self {
        Self {
            components: ssd
                .components
                .iter()
                .map(|c| ComponentSpec {
                    name: c.name.clone(),
                    fmu: c.source.clone(),
                    parameters: c.parameters.clone(),
                    connectors: c.connectors.clone(),
                    origin: c.origin.clone(),
                })
                .collect(),
            connections: ssd
                .connections
                .iter()
                .map(|c| ConnectionSpec {
                    start_element: c.start_element.clone(),
                    start_connector: c.start_connector.clone(),
                    end_element: c.end_element.clone(),
                    end_connector: c.end_connector.clone(),
                    factor: c.factor,
                    offset: c.offset,
                    origin: c.origin.to_string(),
                })
                .collect(),
            system_inputs: ssd
                .system_connections
                .iter()
                .filter(|c| c.direction == ConnectorKind::Input)
                .map(SystemPortSpec::from_ssp)
                .collect(),
            system_outputs: ssd
                .system_connections
                .iter()
                .filter(|c| c.direction == ConnectorKind::Output)
                .map(SystemPortSpec::from_ssp)
                .collect(),
            single_fmu: false,
        }
    }

    /// A single FMU as a system of one component called `name`.
    pub fn single(name: &str, fmu: &Path) -> Self {
        Self {
            components: vec![ComponentSpec {
                name: name.to_string(),
                fmu: FmuSource::Path(fmu.to_path_buf()),
                parameters: Vec::new(),
                connectors: Vec::new(),
                origin: Origin {
                    file: fmu.to_path_buf(),
                    line: 0,
                },
            }],
            connections: Vec::new(),
            system_inputs: Vec::new(),
            system_outputs: Vec::new(),
            single_fmu: true,
        }
    }
}

/// Settings of one run.
#[derive(Clone)]
pub struct RunOptions {
    /// `t0` in s.
    pub start_time: f64,
    /// Stop time in s.
    pub stop_time: f64,
    /// Communication step `h` in s.
    pub step: f64,
    /// Coupling.
    pub algorithm: Algorithm,
    /// Variables to record (`component.variable`); empty: every output of every component.
    pub record: Vec<String>,
    /// Input tables.
    pub inputs: Vec<InputTable>,
    /// Tell the observer of [`crate::master::run_observed`] how far the run got.
    pub progress: bool,
    /// Receives the FMUs' log messages (default: stderr).
    pub logger: Option<Logger>,
}

/// Why and where a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    /// Communication point where the failed step began (the last recorded row).
    pub time: f64,
    /// The failed call.
    pub error: CallError,
}

/// Why a run ended before the stop time without an error.
#[derive(Debug, Clone, PartialEq)]
pub enum EarlyEnd {
    /// A component returned `fmi2Discard` from `fmi2DoStep` and then reported
    /// `fmi2Terminated`: it asked to end the run. The last row, at the component's
    /// `fmi2LastSuccessfulTime`, holds the outputs read after the step, status 2.
    Terminated {
        /// The component.
        component: String,
        /// Its last successful time (the last row's time).
        time: f64,
    },
    /// The caller cancelled the run (SIGINT/SIGTERM); the last row, `NaN` in every column
    /// and status [`STATUS_CANCELLED`], is at the point the next step would have reached.
    Cancelled {
        /// The last communication point reached (the last row before the stop row).
        time: f64,
    },
}

/// The `status` cell of the row that marks a cancelled run.
pub const STATUS_CANCELLED: i32 = -1;

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Steps completed.
    pub steps: u64,
    /// Steps planned.
    pub planned_steps: u64,
    /// Rows written (without the stop row).
    pub rows: u64,
    /// The early stop on an error, if any.
    pub stop: Option<Stop>,
    /// The early end without an error (the model asked for it, or the caller cancelled), if any.
    pub end: Option<EarlyEnd>,
    /// Wall time of the stepping loop.
    pub loop_time: Duration,
    /// Order in which Gauss–Seidel steps the components (names).
    pub order: Vec<String>,
}
