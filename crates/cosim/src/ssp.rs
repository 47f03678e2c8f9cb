//! SSP 1.0 system descriptions: an `.ssd` file alone or an `.ssp` archive.
//!
//! What is read (SSP 1.0, element names without namespace prefix):
//! - `SystemStructureDescription` → one `System` (its `name`), and `DefaultExperiment`
//!   (`startTime`, `stopTime`);
//! - `System/SimulationInformation/FixedStepMaster@stepSize` as the default communication step;
//! - `System/Elements/Component` of type `application/x-fmu-sharedlibrary` (the default) with
//!   `name`, `source` (a relative URI, resolved against the `.ssd`'s folder — inside an `.ssp`
//!   against the archive root, e.g. `resources/x.fmu`; `file:` URIs are accepted too) and
//!   `implementation` (`any` or `CoSimulation`);
//! - `Connectors/Connector` (`name`, `kind`, type element `Real`/`Integer`/`Boolean`/`String`/
//!   `Enumeration`) of components;
//! - `Connections/Connection` (`startElement`/`startConnector` → `endElement`/`endConnector`,
//!   optional `LinearTransformation` with `factor`/`offset`);
//! - `ParameterBindings/ParameterBinding` on components and on the system: inline
//!   `ParameterValues/ParameterSet` or `source="x.ssv"`, with `prefix` (removed from parameter
//!   names before matching, as SSP 1.0 defines). A binding on the system names parameters
//!   `component.variable`.
//!
//! - the system's own `Connectors` and the connections to and from them: a system input feeds
//!   component inputs (driven from a CSV column of the same name, else 0, as in `fmpy.ssp`), a
//!   system output is recorded under its own name.
//!
//! Not supported (refused with an error naming element and line): nested systems, pass-through
//! connections between two system connectors, parameter mappings, components of other types.
//! Everything else (annotations, geometry, signal dictionaries, units) is ignored.
//!
//! Elements of an `.ssd` or `.ssv` may nest at most [`MAX_DEPTH`] (256) deep; a deeper file is
//! refused with the line of the first element too deep.

use std::path::{Path, PathBuf};

use crankcheck_fmi2_import::FmuSource;
use crankcheck_fmi2_import::archive;
use crankcheck_fmi2_import::xml::{Element, XmlError, parse_document, read_file};

/// Errors of the SSP reader.
#[derive(Debug, thiserror::Error)]
pub enum SspError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The `.ssp` archive could not be unpacked.
    #[error(transparent)]
    Archive(#[from] crankcheck_fmi2_import::ImportError),
    /// A syntax error or a refused element, with its line.
    #[error("{path}: {source}")]
    Xml {
        /// The file.
        path: PathBuf,
        /// Line and message.
        source: XmlError,
    },
}

/// Connector kinds of SSP 1.0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorKind {
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `inout`.
    Inout,
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
}

/// The type element of a connector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorType {
    /// `Real`.
    Real,
    /// `Integer`.
    Integer,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
    /// `Enumeration`.
    Enumeration,
    /// `Binary`.
    Binary,
}

/// A connector of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    /// Name (= the FMU variable's name).
    pub name: String,
    /// Kind.
    pub kind: ConnectorKind,
    /// Type, if given.
    pub kind_type: Option<ConnectorType>,
    /// Line in the `.ssd`.
    pub line: usize,
}

/// A parameter value from a parameter set.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterValue {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer`.
    Integer(i32),
    /// `ssv:Boolean`.
    Boolean(bool),
    /// `ssv:String`.
    String(String),
    /// `ssv:Enumeration` (the literal's name).
    Enumeration(String),
}

/// One bound parameter of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Variable name inside the component.
    pub name: String,
    /// Value.
    pub value: ParameterValue,
    /// `unit` of an `ssv:Real` value, if given (converted to the variable's unit when set).
    pub unit: Option<String>,
    /// Where it was read: file and line.
    pub origin: Origin,
}

/// File and line of an element.
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// The `.ssd` or `.ssv` file (for an `.ssp`, the path inside the archive is shown after it).
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: line {}", self.file.display(), self.line)
    }
}

/// A component (an FMU) of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Instance name.
    pub name: String,
    /// The FMU, resolved: a file or folder, or an entry of the `.ssp` read in place.
    pub source: FmuSource,
    /// Connectors.
    pub connectors: Vec<Connector>,
    /// Bound parameters, in binding order (a later binding of the same name wins).
    pub parameters: Vec<Parameter>,
    /// Where the component was declared.
    pub origin: Origin,
}

/// A connection from an output to an input: `end = factor · start + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Component the value comes from.
    pub start_element: String,
    /// Its connector.
    pub start_connector: String,
    /// Component the value goes to.
    pub end_element: String,
    /// Its connector.
    pub end_connector: String,
    /// Linear transformation factor (1 when absent).
    pub factor: f64,
    /// Linear transformation offset (0 when absent).
    pub offset: f64,
    /// Where the connection was declared.
    pub origin: Origin,
}

/// A connection between one of the system's own connectors and a component connector:
/// a system input feeds component inputs (`component = factor · system + offset`), a component
/// output feeds a system output.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemConnection {
    /// Name of the system connector.
    pub system_connector: String,
    /// `Input` (system → component) or `Output` (component → system).
    pub direction: ConnectorKind,
    /// The component.
    pub element: String,
    /// Its connector.
    pub connector: String,
    /// Linear transformation factor (1 when absent).
    pub factor: f64,
    /// Linear transformation offset (0 when absent).
    pub offset: f64,
    /// Where the connection was declared.
    pub origin: Origin,
}

/// A system read from an `.ssd` or `.ssp`.
#[derive(Debug)]
pub struct SystemDescription {
    /// `SystemStructureDescription@name`.
    pub name: String,
    /// `System@name`.
    pub system_name: String,
    /// Components in document order.
    pub components: Vec<Component>,
    /// Connections between components, in document order.
    pub connections: Vec<Connection>,
    /// The system's own connectors.
    pub system_connectors: Vec<Connector>,
    /// Connections to and from the system's own connectors, in document order.
    pub system_connections: Vec<SystemConnection>,
    /// `DefaultExperiment@startTime`.
    pub start_time: Option<f64>,
    /// `DefaultExperiment@stopTime`.
    pub stop_time: Option<f64>,
    /// `FixedStepMaster@stepSize`.
    pub step_size: Option<f64>,
    /// Keeps the unpacked files of an `.ssp` (other than its FMUs) while the system is used.
    _unpacked: Option<tempfile::TempDir>,
}

impl SystemDescription {
    /// Reads an `.ssd` file, or an `.ssp` archive (zip with `SystemStructure.ssd`).
    pub fn open(path: &Path) -> Result<Self, SspError> {
        let is_ssp = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ssp"));
        if is_ssp {
            // The FMUs are read in place from the archive when they are opened, instead of
            // being copied out and deleted again. Anything else the SSD may refer to (parameter
            // files, …) is unpacked into a temporary folder; when there is nothing else, the
            // SSD is read from the archive and no folder is made.
            let is_fmu = |relative: &Path| {
                relative
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
            };
            let ssd_name = Path::new("SystemStructure.ssd");
            let files = archive::file_entries(path)?;
            let shown = path.join("SystemStructure.ssd");
            let others = files.iter().any(|(_, r)| !is_fmu(r) && r != ssd_name);
            let (base, dir, packed, text) = if others {
                let dir = archive::temp_folder()?;
                let packed = archive::unpack_into_except(path, dir.path(), |r| !is_fmu(r))?;
                let text = read_file(&dir.path().join(ssd_name)).map_err(|e| SspError::Io {
                    path: shown.clone(),
                    source: e,
                })?;
                (dir.path().to_path_buf(), Some(dir), packed, text)
            } else {
                let Some((entry, _)) = files.iter().find(|(_, r)| r == ssd_name) else {
                    return Err(SspError::Io {
                        path: shown,
                        source: std::io::ErrorKind::NotFound.into(),
                    });
                };
                let bytes = archive::read_entry(path, entry)?;
                let text = crankcheck_fmi2_import::xml::decode_bytes(bytes);
                (path.to_path_buf(), None, files, text)
            };
            let mut system = parse_ssd(&text, &base, &shown)?;
            for c in &mut system.components {
                let FmuSource::Path(resolved) = &c.source else {
                    continue;
                };
                let Ok(relative) = resolved.strip_prefix(&base) else {
                    continue;
                };
                // A source inside the archive that is not there is reported as an entry of the
                // archive, not as a path in the temporary folder.
                let entry = match packed.iter().find(|(_, r)| r == relative) {
                    Some((entry, _)) => entry.clone(),
                    None if !resolved.exists() => relative
                        .components()
                        .map(|p| p.as_os_str().to_string_lossy())
                        .collect::<Vec<_>>()
                        .join("/"),
                    None => continue,
                };
                c.source = FmuSource::Packed {
                    archive: path.to_path_buf(),
                    entry,
                };
            }
            system._unpacked = dir;
            Ok(system)
        } else {
            let text = read_file(path).map_err(|e| SspError::Io {
                path: path.to_path_buf(),
                source: e,
            })?;
            let base = path.parent().unwrap_or(Path::new("."));
            parse_ssd(&text, base, path)
        }
    }

    /// The component called `name`.
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }
}

/// The deepest element nesting an `.ssd` or `.ssv` file may have (SSP files need about 10): the
/// XML reader's own limit, which refuses a deeper file with the line of the first element too deep.
pub const MAX_DEPTH: usize = crankcheck_fmi2_import::xml::MAX_XML_DEPTH;

/// Parses an `.ssd` or `.ssv` document (at most [`MAX_DEPTH`] levels deep).
fn parse_limited(text: &str) -> Result<Element, XmlError> {
    parse_document(text)
}

/// Resolves an SSP `source` URI reference against `base`.
pub fn resolve_source(base: &Path, source: &str) -> PathBuf {
    let decoded = percent_encoding::percent_decode_str(source)
        .decode_utf8_lossy()
        .into_owned();
    if let Some(rest) = decoded.strip_prefix("file://") {
        // file:///abs/path or file://host/path (host ignored for localhost/empty)
        let path = rest.strip_prefix("localhost").unwrap_or(rest);
        return PathBuf::from(path);
    }
    if let Some(rest) = decoded.strip_prefix("file:") {
        return PathBuf::from(rest);
    }
    base.join(decoded)
}

struct Ctx<'a> {
    base: &'a Path,
    file: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, e: XmlError) -> SspError {
        SspError::Xml {
            path: self.file.to_path_buf(),
            source: e,
        }
    }

    fn origin(&self, e: &Element) -> Origin {
        Origin {
            file: self.file.to_path_buf(),
            line: e.line,
        }
    }
}

/// Parses the text of an `.ssd`; `base` is the folder `source` references resolve against and
/// `file` names the document in errors.
pub fn parse_ssd(text: &str, base: &Path, file: &Path) -> Result<SystemDescription, SspError> {
    let ctx = Ctx { base, file };
    let root = parse_limited(text).map_err(|e| ctx.err(e))?;
    if root.name != "SystemStructureDescription" {
        return Err(ctx.err(root.error(format!(
            "expected the root element <ssd:SystemStructureDescription>, found <{}>",
            root.name
        ))));
    }
    let name = root.attr("name").unwrap_or_default().to_string();
    let system = root.child("System").ok_or_else(|| {
        ctx.err(root.error("<SystemStructureDescription> lacks its <System>".into()))
    })?;
    let (start_time, stop_time) = match root.child("DefaultExperiment") {
        Some(de) => (
            de.parse_attr::<f64>("startTime").map_err(|e| ctx.err(e))?,
            de.parse_attr::<f64>("stopTime").map_err(|e| ctx.err(e))?,
        ),
        None => (None, None),
    };
    let step_size = match system
        .child("SimulationInformation")
        .and_then(|s| s.child("FixedStepMaster"))
    {
        Some(f) => f.parse_attr::<f64>("stepSize").map_err(|e| ctx.err(e))?,
        None => None,
    };

    let mut components = read_components(&ctx, system)?;
    bind_system_parameters(&ctx, system, &mut components)?;

    let mut system_connectors = Vec::new();
    if let Some(list) = system.child("Connectors") {
        for c in list.children_named("Connector") {
            system_connectors.push(read_connector(&ctx, c, "system")?);
        }
    }
    let mut connections = Vec::new();
    let mut system_connections = Vec::new();
    if let Some(list) = system.child("Connections") {
        for c in list.children_named("Connection") {
            match read_connection(&ctx, c, &components, &system_connectors)? {
                Read::Internal(k) => connections.push(k),
                Read::System(k) => system_connections.push(k),
            }
        }
    }

    Ok(SystemDescription {
        name,
        system_name: system.attr("name").unwrap_or_default().to_string(),
        components,
        connections,
        system_connectors,
        system_connections,
        start_time,
        stop_time,
        step_size,
        _unpacked: None,
    })
}

/// The components of `<Elements>`, in document order; nested systems and signal
/// dictionaries are refused, and so is a component name used twice.
fn read_components(ctx: &Ctx<'_>, system: &Element) -> Result<Vec<Component>, SspError> {
    let mut components = Vec::new();
    if let Some(elements) = system.child("Elements") {
        for element in &elements.children {
            match element.name.as_str() {
                "Component" => components.push(read_component(ctx, element)?),
                "System" => {
                    return Err(ctx.err(element.error(
                        "nested <System> elements are not supported; flatten the system".into(),
                    )));
                }
                "SignalDictionaryReference" => {
                    return Err(ctx.err(
                        element.error("<SignalDictionaryReference> is not supported".into()),
                    ));
                }
                _ => {}
            }
        }
    }
    for (i, c) in components.iter().enumerate() {
        if components[..i].iter().any(|o| o.name == c.name) {
            return Err(SspError::Xml {
                path: ctx.file.to_path_buf(),
                source: XmlError {
                    line: c.origin.line,
                    message: format!("component name \"{}\" is used twice", c.name),
                },
            });
        }
    }
    Ok(components)
}

/// The system's own parameter bindings, whose names are `component.variable`: each is added
/// to the component with the longest name that prefixes it.
fn bind_system_parameters(
    ctx: &Ctx<'_>,
    system: &Element,
    components: &mut [Component],
) -> Result<(), SspError> {
    // System-level parameter bindings: names are `component.variable`.
    if let Some(bindings) = system.child("ParameterBindings") {
        for binding in bindings.children_named("ParameterBinding") {
            for p in read_binding(ctx, binding)? {
                let target = components
                    .iter_mut()
                    .filter(|c| p.name.starts_with(&format!("{}.", c.name)))
                    .max_by_key(|c| c.name.len());
                match target {
                    Some(c) => {
                        let name = p.name[c.name.len() + 1..].to_string();
                        c.parameters.push(Parameter { name, ..p });
                    }
                    None => {
                        return Err(SspError::Xml {
                            path: p.origin.file.clone(),
                            source: XmlError {
                                line: p.origin.line,
                                message: format!(
                                    "parameter \"{}\" bound on the system names no component (expected component.variable)",
                                    p.name
                                ),
                            },
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

fn read_component(ctx: &Ctx<'_>, e: &Element) -> Result<Component, SspError> {
    let name = e.required_attr("name").map_err(|x| ctx.err(x))?.to_string();
    let kind = e.attr("type").unwrap_or("application/x-fmu-sharedlibrary");
    if kind != "application/x-fmu-sharedlibrary" {
        return Err(ctx.err(e.error(format!(
            "component \"{name}\": type \"{kind}\" is not supported (only application/x-fmu-sharedlibrary)"
        ))));
    }
    if let Some(implementation) = e.attr("implementation")
        && implementation != "any"
        && implementation != "CoSimulation"
    {
        return Err(ctx.err(e.error(format!(
            "component \"{name}\": implementation \"{implementation}\" is not supported (only CoSimulation)"
        ))));
    }
    let source = e.required_attr("source").map_err(|x| ctx.err(x))?;
    let mut connectors = Vec::new();
    if let Some(list) = e.child("Connectors") {
        for c in list.children_named("Connector") {
            connectors.push(read_connector(ctx, c, &name)?);
        }
    }
    let mut parameters = Vec::new();
    if let Some(bindings) = e.child("ParameterBindings") {
        for binding in bindings.children_named("ParameterBinding") {
            parameters.extend(read_binding(ctx, binding)?);
        }
    }
    Ok(Component {
        source: FmuSource::Path(resolve_source(ctx.base, source)),
        name,
        connectors,
        parameters,
        origin: ctx.origin(e),
    })
}

fn read_connector(ctx: &Ctx<'_>, c: &Element, component: &str) -> Result<Connector, SspError> {
    let name = c.required_attr("name").map_err(|x| ctx.err(x))?.to_string();
    let kind = match c.required_attr("kind").map_err(|x| ctx.err(x))? {
        "input" => ConnectorKind::Input,
        "output" => ConnectorKind::Output,
        "inout" => ConnectorKind::Inout,
        "parameter" => ConnectorKind::Parameter,
        "calculatedParameter" => ConnectorKind::CalculatedParameter,
        other => {
            return Err(ctx.err(c.error(format!(
                "connector \"{component}.{name}\": kind \"{other}\" is not one of input, output, inout, parameter, calculatedParameter"
            ))));
        }
    };
    let kind_type = c.children.iter().find_map(|t| match t.name.as_str() {
        "Real" => Some(ConnectorType::Real),
        "Integer" => Some(ConnectorType::Integer),
        "Boolean" => Some(ConnectorType::Boolean),
        "String" => Some(ConnectorType::String),
        "Enumeration" => Some(ConnectorType::Enumeration),
        "Binary" => Some(ConnectorType::Binary),
        _ => None,
    });
    Ok(Connector {
        name,
        kind,
        kind_type,
        line: c.line,
    })
}

enum Read {
    Internal(Connection),
    System(SystemConnection),
}

fn linear_transformation(ctx: &Ctx<'_>, c: &Element) -> Result<(f64, f64), SspError> {
    let (mut factor, mut offset) = (1.0, 0.0);
    if let Some(t) = c.child("LinearTransformation") {
        factor = t
            .parse_attr::<f64>("factor")
            .map_err(|x| ctx.err(x))?
            .unwrap_or(1.0);
        offset = t
            .parse_attr::<f64>("offset")
            .map_err(|x| ctx.err(x))?
            .unwrap_or(0.0);
    }
    if let Some(other) = c
        .children
        .iter()
        .find(|t| t.name.ends_with("MappingTransformation"))
    {
        return Err(
            ctx.err(other.error(format!("<{}> is not supported on connections", other.name)))
        );
    }
    Ok((factor, offset))
}

fn check_component_connector(
    ctx: &Ctx<'_>,
    c: &Element,
    components: &[Component],
    element: &str,
    connector: &str,
) -> Result<(), SspError> {
    let Some(component) = components.iter().find(|k| k.name == element) else {
        return Err(ctx.err(c.error(format!(
            "connection names the element \"{element}\", which is not a component of the system"
        ))));
    };
    if !component.connectors.is_empty() && !component.connectors.iter().any(|k| k.name == connector)
    {
        return Err(ctx.err(c.error(format!(
            "connection names the connector \"{element}.{connector}\", which component \"{element}\" does not declare"
        ))));
    }
    Ok(())
}

fn read_connection(
    ctx: &Ctx<'_>,
    c: &Element,
    components: &[Component],
    system_connectors: &[Connector],
) -> Result<Read, SspError> {
    let start_connector = c
        .required_attr("startConnector")
        .map_err(|x| ctx.err(x))?
        .to_string();
    let end_connector = c
        .required_attr("endConnector")
        .map_err(|x| ctx.err(x))?
        .to_string();
    let (factor, offset) = linear_transformation(ctx, c)?;
    let system = |name: &str, wanted: ConnectorKind| -> Result<(), SspError> {
        match system_connectors.iter().find(|k| k.name == name) {
            Some(k) if k.kind == wanted || k.kind == ConnectorKind::Inout => Ok(()),
            Some(k) => Err(ctx.err(c.error(format!(
                "the system connector \"{name}\" is of kind {:?}; here it must be {wanted:?}",
                k.kind
            )))),
            None => Err(ctx.err(c.error(format!(
                "connection names the system connector \"{name}\", which the system does not declare"
            )))),
        }
    };
    let (start_element, end_element) = match (c.attr("startElement"), c.attr("endElement")) {
        (Some(s), Some(e)) => (s, e),
        (None, Some(e)) => {
            system(&start_connector, ConnectorKind::Input)?;
            check_component_connector(ctx, c, components, e, &end_connector)?;
            return Ok(Read::System(SystemConnection {
                system_connector: start_connector,
                direction: ConnectorKind::Input,
                element: e.to_string(),
                connector: end_connector,
                factor,
                offset,
                origin: ctx.origin(c),
            }));
        }
        (Some(s), None) => {
            system(&end_connector, ConnectorKind::Output)?;
            check_component_connector(ctx, c, components, s, &start_connector)?;
            if factor != 1.0 || offset != 0.0 {
                return Err(ctx.err(c.error(format!(
                    "a linear transformation on the connection to the system output \"{end_connector}\" is not supported"
                ))));
            }
            return Ok(Read::System(SystemConnection {
                system_connector: end_connector,
                direction: ConnectorKind::Output,
                element: s.to_string(),
                connector: start_connector,
                factor,
                offset,
                origin: ctx.origin(c),
            }));
        }
        (None, None) => {
            return Err(ctx.err(c.error(format!(
                "connection {start_connector} → {end_connector} joins two system connectors; pass-through connections are not supported"
            ))));
        }
    };
    check_component_connector(ctx, c, components, start_element, &start_connector)?;
    check_component_connector(ctx, c, components, end_element, &end_connector)?;
    Ok(Read::Internal(Connection {
        start_element: start_element.to_string(),
        start_connector,
        end_element: end_element.to_string(),
        end_connector,
        factor,
        offset,
        origin: ctx.origin(c),
    }))
}

fn read_binding(ctx: &Ctx<'_>, b: &Element) -> Result<Vec<Parameter>, SspError> {
    if let Some(m) = b.child("ParameterMapping") {
        return Err(ctx.err(m.error("<ParameterMapping> is not supported".into())));
    }
    let kind = b.attr("type").unwrap_or("application/x-ssp-parameter-set");
    if kind != "application/x-ssp-parameter-set" {
        return Err(ctx.err(b.error(format!(
            "<ParameterBinding> type \"{kind}\" is not supported (only application/x-ssp-parameter-set)"
        ))));
    }
    let prefix = b.attr("prefix").unwrap_or("");
    let mut raw = Vec::new();
    if let Some(source) = b.attr("source") {
        let path = resolve_source(ctx.base, source);
        let text = read_file(&path).map_err(|e| SspError::Io {
            path: path.clone(),
            source: e,
        })?;
        let ssv_ctx = Ctx {
            base: path.parent().unwrap_or(ctx.base),
            file: &path,
        };
        let root = parse_limited(&text).map_err(|e| ssv_ctx.err(e))?;
        if root.name != "ParameterSet" {
            return Err(ssv_ctx.err(root.error(format!(
                "expected the root element <ssv:ParameterSet>, found <{}>",
                root.name
            ))));
        }
        raw.extend(read_parameter_set(&ssv_ctx, &root)?);
    }
    if let Some(values) = b.child("ParameterValues") {
        for set in values.children_named("ParameterSet") {
            raw.extend(read_parameter_set(ctx, set)?);
        }
    }
    Ok(raw
        .into_iter()
        .filter_map(|p| {
            p.name.strip_prefix(prefix).map(|rest| Parameter {
                name: rest.to_string(),
                ..p.clone()
            })
        })
        .collect())
}

fn read_parameter_set(ctx: &Ctx<'_>, set: &Element) -> Result<Vec<Parameter>, SspError> {
    let mut out = Vec::new();
    let Some(list) = set.child("Parameters") else {
        return Ok(out);
    };
    for p in list.children_named("Parameter") {
        let name = p.required_attr("name").map_err(|x| ctx.err(x))?.to_string();
        let Some(v) = p.children.iter().find(|c| {
            matches!(
                c.name.as_str(),
                "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"
            )
        }) else {
            return Err(ctx.err(p.error(format!(
                "parameter \"{name}\" has no value element (Real, Integer, Boolean, String, Enumeration)"
            ))));
        };
        let text = v.required_attr("value").map_err(|x| ctx.err(x))?;
        let in_param = |e: XmlError| {
            ctx.err(XmlError {
                line: e.line,
                message: format!("parameter \"{name}\": {}", e.message),
            })
        };
        let value = match v.name.as_str() {
            "Real" => ParameterValue::Real(
                v.parse_attr::<f64>("value")
                    .map_err(in_param)?
                    .unwrap_or_default(),
            ),
            "Integer" => ParameterValue::Integer(
                v.parse_attr::<i32>("value")
                    .map_err(in_param)?
                    .unwrap_or_default(),
            ),
            "Boolean" => {
                ParameterValue::Boolean(v.bool_attr("value").map_err(in_param)?.unwrap_or_default())
            }
            "String" => ParameterValue::String(text.to_string()),
            "Enumeration" => ParameterValue::Enumeration(text.to_string()),
            _ => {
                return Err(ctx.err(v.error(format!(
                    "parameter \"{name}\": Binary values are not supported"
                ))));
            }
        };
        out.push(Parameter {
            name,
            value,
            unit: if v.name == "Real" {
                v.attr("unit").map(str::to_string)
            } else {
                None
            },
            origin: ctx.origin(p),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="demo" generationTool="x">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A%20b.fmu" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="k" kind="parameter"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="k"><ssv:Real value="3.5"/></ssv:Parameter>
                  <ssv:Parameter name="n"><ssv:Integer value="-2"/></ssv:Parameter>
                  <ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
                  <ssv:Parameter name="file"><ssv:String value="t.csv"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
        <ssd:ElementGeometry x1="0" y1="0" x2="1" y2="1"/>
      </ssd:Component>
      <ssd:Component name="b" source="b.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="N.m"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">
        <ssc:LinearTransformation factor="2" offset="-1"/>
      </ssd:Connection>
    </ssd:Connections>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues><ssv:ParameterSet version="1.0" name="sys"><ssv:Parameters>
          <ssv:Parameter name="b.gain"><ssv:Real value="0.25" unit="N.m"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:SimulationInformation><ssd:FixedStepMaster description="fixed" stepSize="0.01"/></ssd:SimulationInformation>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.5" stopTime="12"><ssd:Annotations/></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;

    fn parse(text: &str) -> Result<SystemDescription, SspError> {
        parse_ssd(text, Path::new("/base"), Path::new("/base/demo.ssd"))
    }

    #[test]
    fn reads_components_connections_bindings_and_experiment() {
        let s = parse(SSD).unwrap();
        assert_eq!(s.name, "demo");
        assert_eq!(s.system_name, "root");
        assert_eq!(
            (s.start_time, s.stop_time, s.step_size),
            (Some(0.5), Some(12.0), Some(0.01))
        );
        assert_eq!(s.components.len(), 2);
        let a = &s.components[0];
        assert_eq!(
            a.source,
            FmuSource::Path(PathBuf::from("/base/resources/A b.fmu"))
        );
        assert_eq!(a.connectors[0].kind, ConnectorKind::Output);
        assert_eq!(a.connectors[0].kind_type, Some(ConnectorType::Real));
        assert_eq!(a.origin.line, 8);
        let values: Vec<_> = a
            .parameters
            .iter()
            .map(|p| (p.name.as_str(), p.value.clone()))
            .collect();
        assert_eq!(
            values,
            [
                ("k", ParameterValue::Real(3.5)),
                ("n", ParameterValue::Integer(-2)),
                ("on", ParameterValue::Boolean(true)),
                ("file", ParameterValue::String("t.csv".into())),
            ]
        );
        let b = &s.components[1];
        assert_eq!(b.parameters[0].name, "gain");
        assert_eq!(b.parameters[0].value, ParameterValue::Real(0.25));
        assert_eq!(b.parameters[0].unit.as_deref(), Some("N.m"));
        assert_eq!(a.parameters[0].unit, None);
        let c = &s.connections[0];
        assert_eq!(
            (
                c.start_element.as_str(),
                c.start_connector.as_str(),
                c.end_element.as_str(),
                c.end_connector.as_str()
            ),
            ("a", "y", "b", "u")
        );
        assert_eq!((c.factor, c.offset), (2.0, -1.0));
    }

    #[test]
    fn system_connectors_and_their_connections() {
        let with_connectors = SSD.replace(
            "<ssd:System name=\"root\">",
            "<ssd:System name=\"root\">\n    <ssd:Connectors><ssd:Connector name=\"in\" kind=\"input\"><ssc:Real/></ssd:Connector><ssd:Connector name=\"out\" kind=\"output\"/></ssd:Connectors>",
        );
        let text = with_connectors.replace(
            "    </ssd:Connections>",
            "      <ssd:Connection startConnector=\"in\" endElement=\"b\" endConnector=\"u\"><ssc:LinearTransformation factor=\"3\"/></ssd:Connection>\n      <ssd:Connection startElement=\"a\" startConnector=\"y\" endConnector=\"out\"/>\n    </ssd:Connections>",
        );
        let s = parse(&text).unwrap();
        assert_eq!(s.system_connectors.len(), 2);
        assert_eq!(s.connections.len(), 1);
        let sc = &s.system_connections;
        assert_eq!(sc.len(), 2);
        assert_eq!(
            (
                sc[0].system_connector.as_str(),
                sc[0].direction,
                sc[0].element.as_str(),
                sc[0].connector.as_str(),
                sc[0].factor
            ),
            ("in", ConnectorKind::Input, "b", "u", 3.0)
        );
        assert_eq!(
            (
                sc[1].system_connector.as_str(),
                sc[1].direction,
                sc[1].element.as_str(),
                sc[1].connector.as_str()
            ),
            ("out", ConnectorKind::Output, "a", "y")
        );
        // An undeclared system connector, a wrong direction and a pass-through are refused.
        let text = with_connectors.replace(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">"#,
            r#"<ssd:Connection startConnector="nope" endElement="b" endConnector="u">"#,
        );
        let msg = parse(&text).unwrap_err().to_string();
        assert!(
            msg.contains("line 37") && msg.contains("\"nope\"") && msg.contains("does not declare"),
            "{msg}"
        );
        let text = with_connectors.replace(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">"#,
            r#"<ssd:Connection startConnector="out" endElement="b" endConnector="u">"#,
        );
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.contains("\"out\" is of kind Output"), "{msg}");
        let text = with_connectors.replace(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">"#,
            r#"<ssd:Connection startConnector="in" endConnector="out">"#,
        );
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.contains("pass-through"), "{msg}");
    }

    #[test]
    fn unknown_element_or_connector_in_connection_is_refused() {
        let text = SSD.replace(
            r#"endElement="b" endConnector="u""#,
            r#"endElement="c" endConnector="u""#,
        );
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.contains("\"c\"") && msg.contains("line 36"), "{msg}");
        let text = SSD.replace(
            r#"endElement="b" endConnector="u""#,
            r#"endElement="b" endConnector="v""#,
        );
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.contains("b.v"), "{msg}");
    }

    #[test]
    fn bad_parameter_value_names_parameter_and_line() {
        let text = SSD.replace(r#"<ssv:Real value="3.5"/>"#, r#"<ssv:Real value="three"/>"#);
        let msg = parse(&text).unwrap_err().to_string();
        assert!(
            msg.contains("line 18") && msg.contains("\"k\"") && msg.contains("three"),
            "{msg}"
        );
    }

    #[test]
    fn bad_connector_kind_and_nested_system_are_refused() {
        let text = SSD.replace(r#"kind="input""#, r#"kind="sideways""#);
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.contains("sideways") && msg.contains("line 31"), "{msg}");
        let text = SSD.replace(
            r#"<ssd:Component name="b" source="b.fmu">"#,
            r#"<ssd:System name="inner"/><ssd:Component name="b" source="b.fmu">"#,
        );
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.contains("nested"), "{msg}");
    }

    #[test]
    fn ssv_file_binding_with_prefix() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("p.ssv"),
            r#"<?xml version="1.0"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p">
  <ssv:Parameters>
    <ssv:Parameter name="a.k"><ssv:Real value="7"/></ssv:Parameter>
    <ssv:Parameter name="other.k"><ssv:Real value="8"/></ssv:Parameter>
    <ssv:Parameter name="a.bad"><ssv:Integer value="1.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#,
        )
        .unwrap();
        let text = SSD.replace(
            "<ssd:ParameterBinding>\n            <ssd:ParameterValues>",
            "<ssd:ParameterBinding source=\"p.ssv\" prefix=\"a.\">\n            <ssd:ParameterValues>",
        );
        let err = parse_ssd(&text, dir.path(), &dir.path().join("x.ssd")).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("p.ssv: line 6") && msg.contains("\"a.bad\""),
            "{msg}"
        );
        std::fs::write(
            dir.path().join("p.ssv"),
            std::fs::read_to_string(dir.path().join("p.ssv"))
                .unwrap()
                .replace(
                    r#"<ssv:Integer value="1.5"/>"#,
                    r#"<ssv:Integer value="4"/>"#,
                ),
        )
        .unwrap();
        let s = parse_ssd(&text, dir.path(), &dir.path().join("x.ssd")).unwrap();
        let a = &s.components[0];
        // From the file (prefix "a." removed, "other.k" skipped), then the inline set (whose
        // names lack the prefix and so do not apply).
        let names: Vec<_> = a
            .parameters
            .iter()
            .map(|p| (p.name.as_str(), p.value.clone()))
            .collect();
        assert_eq!(
            names,
            [
                ("k", ParameterValue::Real(7.0)),
                ("bad", ParameterValue::Integer(4))
            ]
        );
    }

    #[test]
    fn deeply_nested_elements_are_refused_with_their_line() {
        // 10⁶ nested elements used to overflow the stack; the limit is MAX_DEPTH.
        let deep = format!(
            "<ssd:SystemStructureDescription name=\"s\">\n{}{}</ssd:SystemStructureDescription>\n",
            "<a>".repeat(1_000_000),
            "</a>".repeat(1_000_000)
        );
        let err = parse(&deep).unwrap_err().to_string();
        assert!(
            err.contains("demo.ssd: line 2: <a> is nested 257 levels deep, deeper than the limit of 256 levels"),
            "{err}"
        );
        // Exactly at the limit the reader goes on (and finds no System).
        let at_limit = format!(
            "<ssd:SystemStructureDescription name=\"s\">{}{}</ssd:SystemStructureDescription>",
            "<a>".repeat(MAX_DEPTH - 1),
            "</a>".repeat(MAX_DEPTH - 1)
        );
        let err = parse(&at_limit).unwrap_err().to_string();
        assert!(!err.contains("nested"), "{err}");
        // A parameter file is read with the same limit.
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("p.ssv"),
            format!(
                "<ssv:ParameterSet name=\"p\">{}{}</ssv:ParameterSet>",
                "<x>".repeat(100_000),
                "</x>".repeat(100_000)
            ),
        )
        .unwrap();
        let text = SSD.replace(
            "<ssd:ParameterBinding>\n            <ssd:ParameterValues>",
            "<ssd:ParameterBinding source=\"p.ssv\">\n            <ssd:ParameterValues>",
        );
        let err = parse_ssd(&text, dir.path(), &dir.path().join("x.ssd"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("p.ssv: line 1: <x> is nested 257 levels deep"),
            "{err}"
        );
    }

    #[test]
    fn source_uris_are_resolved() {
        assert_eq!(
            resolve_source(Path::new("/x"), "a%23b.fmu"),
            PathBuf::from("/x/a#b.fmu")
        );
        assert_eq!(
            resolve_source(Path::new("/x"), "file:///abs/c.fmu"),
            PathBuf::from("/abs/c.fmu")
        );
        assert_eq!(
            resolve_source(Path::new("/x"), "file:/abs/c.fmu"),
            PathBuf::from("/abs/c.fmu")
        );
    }
}
