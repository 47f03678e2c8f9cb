//! MDF 4 logs on the command line: nominated signals from MDF channels, aligned to one time
//! base when they come from groups of different rates, and `crankcheck mdf dump`.
//!
//! A log is MDF when its name ends in `.mf4` or `.mdf` (any case) or it starts with the MDF
//! identification. A nomination's `column` names a channel: its recorded name, or for INCA's
//! `name\source` the part before the `\`; `group` and `source` pick one of several channels
//! of that name. The time of each channel is its group's master channel. When every
//! nominated channel shares one time base the samples are used as recorded (as a CSV log's
//! rows are); otherwise they are aligned to `signals.sample_rate_hz` by
//! [`crankcheck_mdf4::resample`] (gear and lock-up as discrete signals). Units recorded in the
//! file are checked against the nominated unit and converted from the file's unit.

use super::error::InputError;
use super::log::{ColumnRequest, Columns, NominatedLog, close_matches_hint};
use super::units::{Quantity, Unit};
use super::vehicle::{GroupSelector, Input, Vehicle};
use crankcheck_mdf4::resample::{self, Kind};
use crankcheck_mdf4::{ChannelRef, MdfError, MdfFile, Signal};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

/// Whether `path` is an MDF log (by its extension or its first bytes).
pub fn is_mdf(path: &Path) -> Result<bool, InputError> {
    // Only a regular file is opened (a FIFO or a device is refused, never read).
    let (mut file, _) = super::input_file::open(path)?;
    let by_name = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mf4") || e.eq_ignore_ascii_case("mdf"));
    if by_name {
        return Ok(true);
    }
    let mut head = [0u8; 8];
    Ok(std::io::Read::read_exact(&mut file, &mut head)
        .is_ok_and(|()| crankcheck_mdf4::has_mdf_magic(&head)))
}

fn mdf_error(error: MdfError) -> InputError {
    InputError::Mdf(error)
}

/// An error about the log at `path` that the MDF reader did not raise.
fn log_error(path: &Path, message: String) -> InputError {
    InputError::File {
        path: path.to_path_buf(),
        message,
    }
}

/// What to look for: a name and the optional group and source.
struct Wanted<'a> {
    name: &'a str,
    group: Option<&'a GroupSelector>,
    source: Option<&'a str>,
    nominated_as: String,
}

/// The channel of `mdf` that `wanted` names (masters excluded); a missing name lists close
/// names with their groups, an ambiguous one the candidates.
fn find_channel(mdf: &MdfFile, wanted: &Wanted) -> Result<ChannelRef, InputError> {
    let base = |name: &str| name.split('\\').next().unwrap_or(name).to_string();
    let mut exact = Vec::new();
    let mut by_base = Vec::new();
    for (g, group) in mdf.groups.iter().enumerate() {
        for (c, channel) in group.channels.iter().enumerate() {
            if channel.is_master() {
                continue;
            }
            let r = ChannelRef {
                group: g,
                channel: c,
            };
            if channel.name == wanted.name {
                exact.push(r);
            } else if base(&channel.name) == wanted.name {
                by_base.push(r);
            }
        }
    }
    let candidates = if exact.is_empty() { by_base } else { exact };
    let selected: Vec<ChannelRef> = candidates
        .iter()
        .copied()
        .filter(|r| {
            let group = &mdf.groups[r.group];
            let channel = &group.channels[r.channel];
            let group_ok = match wanted.group {
                None => true,
                Some(GroupSelector::Index(i)) => r.group == *i,
                Some(GroupSelector::Name(n)) => {
                    group.name.as_deref() == Some(n) || group.source.as_deref() == Some(n)
                }
            };
            let source_ok = wanted.source.is_none_or(|s| {
                channel.name.split_once('\\').is_some_and(|(_, p)| p == s)
                    || channel.source.as_deref() == Some(s)
                    || channel.source_path.as_deref() == Some(s)
                    || group.source.as_deref() == Some(s)
            });
            group_ok && source_ok
        })
        .collect();
    let describe = |r: &ChannelRef| {
        let group = &mdf.groups[r.group];
        let channel = &group.channels[r.channel];
        let mut text = format!("`{}` (group {}", channel.name, r.group);
        if let Some(n) = &group.name {
            text.push_str(&format!(" `{n}`"));
        }
        if let Some(s) = channel.source.as_ref().or(group.source.as_ref()) {
            text.push_str(&format!(", source `{s}`"));
        }
        text.push(')');
        text
    };
    match selected.as_slice() {
        [one] => Ok(*one),
        [] if !candidates.is_empty() => Err(log_error(
            mdf.path(),
            format!(
                "no channel `{}` with{}{} (nominated as {}); channels of that name: {}",
                wanted.name,
                wanted
                    .group
                    .map(|g| format!(" group {g}"))
                    .unwrap_or_default(),
                wanted
                    .source
                    .map(|s| format!(" source `{s}`"))
                    .unwrap_or_default(),
                wanted.nominated_as,
                candidates
                    .iter()
                    .map(describe)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
        [] => {
            let names: Vec<String> = mdf
                .channels()
                .filter(|(_, c)| !c.is_master())
                .map(|(g, c)| format!("{} (group {})", c.name, g.index))
                .collect();
            Err(InputError::MissingColumn {
                path: mdf.path().to_path_buf(),
                column: wanted.name.to_string(),
                nominated_as: wanted.nominated_as.clone(),
                hint: close_matches_hint(wanted.name, &names),
            })
        }
        many => Err(log_error(
            mdf.path(),
            format!(
                "{} channels are named `{}` (nominated as {}): {}; add `group` or `source` to \
             the nomination",
                many.len(),
                wanted.name,
                wanted.nominated_as,
                many.iter().map(describe).collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}

/// The unit a file's unit text names (`rpm`, `1/min`, `Nm`, `°C`, …), if it is one the chain
/// knows.
pub fn file_unit(text: &str) -> Option<Unit> {
    let t = text.trim();
    Some(match t {
        "rpm" | "1/min" | "min-1" | "min^-1" | "U/min" | "r/min" => Unit::Rpm,
        "rad/s" | "1/s" => Unit::RadPerS,
        "degC" | "°C" | "deg C" | "C" | "grad C" => Unit::DegC,
        "K" => Unit::Kelvin,
        "Nm" | "N.m" | "N·m" | "N m" | "N*m" => Unit::NewtonMetre,
        "s" | "sec" => Unit::Second,
        "ms" => Unit::Millisecond,
        "" | "-" | "1" => Unit::One,
        _ => return None,
    })
}

/// The unit to convert a channel by: the file's when it names one of the nominated quantity,
/// else the nominated one (the file gives none, or a text the chain does not know: warned).
fn unit_for(
    recorded: &str,
    nominated: Unit,
    channel: &str,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Unit, InputError> {
    if nominated.quantity() == Quantity::Dimensionless || recorded.trim().is_empty() {
        return Ok(nominated);
    }
    match file_unit(recorded) {
        Some(unit) if unit.quantity() == nominated.quantity() => {
            if unit != nominated {
                warnings.push(format!(
                    "{}: `{channel}` is recorded in `{recorded}`, nominated in `{nominated}`: \
                     converted from `{recorded}`",
                    path.display()
                ));
            }
            Ok(unit)
        }
        Some(unit) => Err(log_error(
            path,
            format!(
                "`{channel}` is recorded in `{recorded}` ({}), but is nominated in `{nominated}` \
             ({})",
                unit.quantity(),
                nominated.quantity()
            ),
        )),
        None => {
            warnings.push(format!(
                "{}: `{channel}`: unit `{recorded}` not recognized; taken as the nominated \
                 `{nominated}`",
                path.display()
            ));
            Ok(nominated)
        }
    }
}

/// Checks that a group's time increases strictly.
fn check_time(path: &Path, group: usize, time_s: &[f64]) -> Result<(), InputError> {
    if let Some(k) = time_s
        .windows(2)
        .position(|p| p[1].partial_cmp(&p[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(log_error(
            path,
            format!(
                "channel group {group}: time does not increase at sample {}: {} s follows {} s",
                k + 1,
                time_s[k + 1],
                time_s[k]
            ),
        ));
    }
    Ok(())
}

/// Reads every nominated signal of `vehicle` from the MDF log at `path`.
pub fn read_nominated(path: &Path, vehicle: &Vehicle) -> Result<NominatedLog, InputError> {
    let mut mdf = MdfFile::open(path).map_err(mdf_error)?;
    let inputs: Vec<Input> = Input::ALL[1..].to_vec();
    let mut refs = Vec::with_capacity(inputs.len());
    for &input in &inputs {
        let n = vehicle.signal(input);
        refs.push(find_channel(
            &mdf,
            &Wanted {
                name: &n.column,
                group: n.group.as_ref(),
                source: n.source.as_deref(),
                nominated_as: format!("{} in {}", input.name(), vehicle.path.display()),
            },
        )?);
    }
    let signals = mdf.read(&refs).map_err(mdf_error)?;
    let mut warnings = Vec::new();
    let time_unit = vehicle.signal(Input::Time).unit;
    let mut columns: Vec<(Arc<Vec<f64>>, Vec<f64>)> = Vec::with_capacity(inputs.len());
    for ((&input, signal), r) in inputs.iter().zip(signals).zip(&refs) {
        let group = &mdf.groups[r.group];
        let channel = &group.channels[r.channel];
        let unit = unit_for(
            &channel.unit,
            vehicle.signal(input).unit,
            &channel.name,
            path,
            &mut warnings,
        )?;
        let master_unit = group.master.map_or("", |m| group.channels[m].unit.as_str());
        let t_unit = unit_for(master_unit, time_unit, "time", path, &mut Vec::new())?;
        // Seconds are kept as they are (and the time stays shared between a group's signals).
        let time = match t_unit {
            Unit::Second => signal.time,
            _ => Arc::new(signal.time.iter().map(|&t| t_unit.to_si(t)).collect()),
        };
        check_time(path, r.group, &time)?;
        let mut values = signal.values;
        values.iter_mut().for_each(|v| *v = unit.to_si(*v));
        columns.push((time, values));
    }
    let shared = columns.windows(2).all(|w| {
        Arc::ptr_eq(&w[0].0, &w[1].0)
            || w[0].0.len() == w[1].0.len()
                && w[0]
                    .0
                    .iter()
                    .zip(w[1].0.iter())
                    .all(|(a, b)| a.to_bits() == b.to_bits())
    });
    let aligned = if shared {
        let time = columns
            .first()
            .map(|c| c.0.as_ref().clone())
            .unwrap_or_default();
        std::iter::once(time)
            .chain(columns.into_iter().map(|c| c.1))
            .collect()
    } else {
        align(
            path,
            vehicle.sample_rate_hz,
            &inputs,
            &columns,
            &mut warnings,
        )?
    };
    if aligned[0].len() < 2 {
        return Err(log_error(
            path,
            format!(
                "{} sample(s) in the nominated channels' common span: at least two are needed",
                aligned[0].len()
            ),
        ));
    }
    if shared {
        warnings.extend(super::log::check_time(
            &Columns {
                path: path.to_path_buf(),
                values: vec![aligned[0].clone()],
                first_data_line: 0,
            },
            0,
        )?);
    }
    Ok(NominatedLog::from_columns(
        path.to_path_buf(),
        aligned,
        warnings,
    ))
}

/// The nominated signals (time, values per input) aligned to `rate_hz` over their common
/// span; `[0]` is the new time base.
fn align(
    path: &Path,
    rate_hz: f64,
    inputs: &[Input],
    columns: &[(Arc<Vec<f64>>, Vec<f64>)],
    warnings: &mut Vec<String>,
) -> Result<Vec<Vec<f64>>, InputError> {
    let (start, end) =
        resample::common_span(columns.iter().map(|c| c.0.as_slice())).ok_or_else(|| {
            log_error(
                path,
                "the nominated channels' time spans do not overlap".to_string(),
            )
        })?;
    let base = resample::time_base(start, end, rate_hz);
    let mut out = Vec::with_capacity(columns.len() + 1);
    for (&input, (time, values)) in inputs.iter().zip(columns) {
        let kind = if matches!(input, Input::Gear | Input::LockupClosed) {
            Kind::Discrete
        } else {
            Kind::Continuous
        };
        out.push(resample::resample(time, values, kind, &base, rate_hz));
    }
    warnings.push(format!(
        "{}: channels of several rates aligned to {rate_hz} Hz over {start} s to {end} s \
         ({} samples)",
        path.display(),
        base.len()
    ));
    out.insert(0, base);
    Ok(out)
}

/// The requested channels of an MDF log (for `spectrum`): channels by name, all from one
/// group; a request in a time unit that names no channel gets the group's master.
pub fn read_columns(path: &Path, requests: &[ColumnRequest]) -> Result<Columns, InputError> {
    let mut mdf = MdfFile::open(path).map_err(mdf_error)?;
    let is_time = |r: &ColumnRequest| r.unit.is_some_and(|u| u.quantity() == Quantity::Time);
    let mut found: Vec<Option<ChannelRef>> = Vec::with_capacity(requests.len());
    for r in requests {
        let wanted = Wanted {
            name: &r.column,
            group: None,
            source: None,
            nominated_as: r.nominated_as.clone(),
        };
        match find_channel(&mdf, &wanted) {
            Ok(c) => found.push(Some(c)),
            Err(_) if is_time(r) => found.push(None),
            Err(e) => return Err(e),
        }
    }
    let refs: Vec<ChannelRef> = found.iter().flatten().copied().collect();
    if let Some(first) = refs.first()
        && let Some(other) = refs.iter().find(|r| r.group != first.group)
    {
        return Err(log_error(
            path,
            format!(
                "the requested channels lie in groups {} and {}; read one group at a time",
                first.group, other.group
            ),
        ));
    }
    let signals: Vec<Signal> = mdf.read(&refs).map_err(mdf_error)?;
    let time = signals
        .first()
        .map(|s| s.time.as_ref().clone())
        .unwrap_or_default();
    let mut next = signals.into_iter();
    let values = requests
        .iter()
        .zip(&found)
        .map(|(r, f)| {
            let raw = match f {
                Some(_) => next.next().map(|s| s.values).unwrap_or_default(),
                None => time.clone(),
            };
            match r.unit {
                Some(unit) => raw.into_iter().map(|v| unit.to_si(v)).collect(),
                None => raw,
            }
        })
        .collect();
    Ok(Columns {
        path: path.to_path_buf(),
        values,
        first_data_line: 0,
    })
}

/// The channel names of an MDF log (for `spectrum` on a raw channel).
pub fn headers(path: &Path) -> Result<Vec<String>, InputError> {
    let mdf = MdfFile::open(path).map_err(mdf_error)?;
    Ok(mdf
        .channels()
        .filter(|(_, c)| !c.is_master())
        .map(|(_, c)| c.name.clone())
        .collect())
}

/// `crankcheck mdf dump FILE [--channel NAME]…`: every channel (or the named ones) with its
/// group, unit and samples, one `time value invalid` line per sample, values printed so
/// that they read back to the same bits.
pub fn dump(path: &Path, names: &[String], out: &mut dyn Write) -> anyhow::Result<()> {
    let mut mdf = MdfFile::open(path)?;
    let mut refs = Vec::new();
    for (g, group) in mdf.groups.iter().enumerate() {
        for (c, channel) in group.channels.iter().enumerate() {
            let numeric = !matches!(channel.data_type, crankcheck_mdf4::file::DataType::Other(_))
                && channel.channel_type != 1;
            if numeric && (names.is_empty() || names.contains(&channel.name)) {
                refs.push(ChannelRef {
                    group: g,
                    channel: c,
                });
            }
        }
    }
    let signals = mdf.read(&refs)?;
    let mut buffer = std::io::BufWriter::new(out);
    for s in &signals {
        let group = &mdf.groups[s.channel.group];
        let channel = &group.channels[s.channel.channel];
        writeln!(
            buffer,
            "# channel\t{}\t{}\t{}\t{}",
            channel.name,
            s.channel.group,
            channel.unit,
            s.values.len()
        )?;
        for ((t, v), bad) in s.time.iter().zip(&s.values).zip(&s.invalid) {
            writeln!(buffer, "{t:?}\t{v:?}\t{}", u8::from(*bad))?;
        }
    }
    buffer.flush()?;
    Ok(())
}

/// `crankcheck mdf nominated LOG`: the nominated signals of a log (CSV or MDF) as the chain
/// receives them: `time` and each input in SI units on one time base, values printed (by
/// `zmij`) so that they read back to the same bits.
pub fn print_nominated(path: &Path, vehicle: &Vehicle, out: &mut dyn Write) -> anyhow::Result<()> {
    let log = super::log::read_nominated(path, vehicle)?;
    for warning in &log.warnings {
        eprintln!("crankcheck: warning: {warning}");
    }
    let mut buffer = std::io::BufWriter::new(out);
    let names: Vec<&str> = Input::ALL.iter().map(|i| i.name()).collect();
    writeln!(buffer, "{}", names.join(","))?;
    let mut number = zmij::Buffer::new();
    let mut line = Vec::with_capacity(256);
    for k in 0..log.len() {
        line.clear();
        for (n, &input) in Input::ALL.iter().enumerate() {
            if n > 0 {
                line.push(b',');
            }
            line.extend_from_slice(number.format(log.get(input)[k]).as_bytes());
        }
        line.push(b'\n');
        buffer.write_all(&line)?;
    }
    buffer.flush()?;
    Ok(())
}

/// The units of a co-simulated system's variables (`component.variable` → unit) from each
/// FMU's modelDescription (`system`: an `.ssd`, `.ssp` or `.fmu`, as `cosim` takes it); a
/// variable without a unit, or of a description that cannot be read, has none.
pub fn cosim_units(system: &Path) -> std::collections::BTreeMap<String, String> {
    use crankcheck_fmi2_import::{FmuSource, read_model_description_of};
    let mut components: Vec<(String, FmuSource)> = Vec::new();
    let is = |ext: &str| {
        system
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case(ext))
    };
    if is("ssd") || is("ssp") {
        if let Ok(ssd) = crankcheck_cosim::ssp::SystemDescription::open(system) {
            components = ssd
                .components
                .iter()
                .map(|c| (c.name.clone(), c.source.clone()))
                .collect();
        }
    } else if let Some(stem) = system.file_stem() {
        let source = FmuSource::Path(system.to_path_buf());
        components.push((stem.to_string_lossy().into_owned(), source));
    }
    let mut units = std::collections::BTreeMap::new();
    for (name, source) in components {
        let Ok(md) = read_model_description_of(&source) else {
            continue;
        };
        for v in md.model_variables {
            if let Some(unit) = v.unit {
                units.insert(format!("{name}.{}", v.name), unit);
            }
        }
    }
    units
}

/// The unit of a `processed.csv` column in an MDF file (`N.m` for the torques, none else).
pub fn processed_unit(column: &str) -> String {
    let torque = column.starts_with("torque.")
        || column.starts_with("crankshaftTorque")
        || column == "referenceTorqueFiltered"
        || column == "deviation";
    if torque { "N.m" } else { "" }.to_string()
}

/// Whether `--format`/`--output` asks for MDF 4 (`mf4`, `mdf`).
pub fn wants_mdf(name: &Path) -> bool {
    name.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mf4") || e.eq_ignore_ascii_case("mdf"))
}

/// Writes the CSV table at `csv_path` (a `time` column first, then numbers, `true`/`false`,
/// or empty cells for missing values) as an MDF 4.10 file at `mf4_path`: one channel group,
/// the time master and one f64 channel per column, with `unit_of(column)` as its unit. Rows
/// are streamed; returns their count.
pub fn csv_to_mf4(
    csv_path: &Path,
    mf4_path: &Path,
    unit_of: impl Fn(&str) -> String,
) -> anyhow::Result<u64> {
    use anyhow::Context;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(csv_path)
        .with_context(|| format!("{}: cannot read", csv_path.display()))?;
    let headers: Vec<String> = reader
        .headers()
        .with_context(|| format!("{}: cannot read the header", csv_path.display()))?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    if headers.first().map(String::as_str) != Some("time") {
        anyhow::bail!(
            "{}: the first column is `{}`, expected `time`",
            csv_path.display(),
            headers.first().map(String::as_str).unwrap_or("")
        );
    }
    let channels: Vec<crankcheck_mdf4::write::ChannelSpec> = headers[1..]
        .iter()
        .map(|name| crankcheck_mdf4::write::ChannelSpec {
            name: name.clone(),
            unit: unit_of(name),
        })
        .collect();
    let file = std::fs::File::create(mf4_path)
        .with_context(|| format!("{}: cannot create", mf4_path.display()))?;
    let cannot_write = || format!("{}: cannot write", mf4_path.display());
    let mut writer = crankcheck_mdf4::write::Writer::begin(
        std::io::BufWriter::with_capacity(1 << 16, file),
        &channels,
    )
    .with_context(cannot_write)?;
    let mut record = csv::StringRecord::new();
    let mut row = vec![0.0; channels.len()];
    while reader
        .read_record(&mut record)
        .with_context(|| format!("{}: cannot read", csv_path.display()))?
    {
        let line = record.position().map_or(0, |p| p.line());
        let mut cells = record.iter().map(|cell| cell_value(cell.trim()));
        let time = cells.next().flatten();
        let Some(time) = time else {
            anyhow::bail!(
                "{}:{line}: column 1 `time`: expected a number",
                csv_path.display()
            );
        };
        for (k, slot) in row.iter_mut().enumerate() {
            *slot = match cells.next() {
                Some(Some(v)) => v,
                Some(None) => anyhow::bail!(
                    "{}:{line}: column {} `{}`: expected a number, true/false or nothing",
                    csv_path.display(),
                    k + 2,
                    headers[k + 1]
                ),
                None => f64::NAN,
            };
        }
        writer.push_row(time, &row).with_context(cannot_write)?;
    }
    let rows = writer.rows();
    writer.finish().with_context(cannot_write)?;
    Ok(rows)
}

/// A CSV cell as a number: a number, `true`/`false` as 1/0, an empty cell as NaN.
fn cell_value(cell: &str) -> Option<f64> {
    match cell {
        "" => Some(f64::NAN),
        "true" => Some(1.0),
        "false" => Some(0.0),
        number => number.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_units_map_to_the_chain_s() {
        assert_eq!(file_unit("1/min"), Some(Unit::Rpm));
        assert_eq!(file_unit(" °C "), Some(Unit::DegC));
        assert_eq!(file_unit("Nm"), Some(Unit::NewtonMetre));
        assert_eq!(file_unit("km/h"), None);
    }

    #[test]
    fn a_unit_of_another_quantity_is_refused_and_an_unknown_one_warned() {
        let path = Path::new("log.mf4");
        let mut warnings = Vec::new();
        let unit = unit_for("rad/s", Unit::Rpm, "nEng", path, &mut warnings).unwrap();
        assert_eq!(unit, Unit::RadPerS);
        assert!(
            warnings[0].contains("converted from `rad/s`"),
            "{warnings:?}"
        );
        let message = unit_for("degC", Unit::Rpm, "nEng", path, &mut warnings)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("`nEng` is recorded in `degC`"),
            "{message}"
        );
        let unit = unit_for("U/s", Unit::Rpm, "nEng", path, &mut warnings).unwrap();
        assert_eq!(unit, Unit::Rpm);
        assert!(warnings[1].contains("not recognized"), "{warnings:?}");
        // Gear and lock-up are not unit-checked.
        assert_eq!(
            unit_for("gear", Unit::One, "g", path, &mut warnings).unwrap(),
            Unit::One
        );
    }

    #[test]
    fn processed_torques_carry_newton_metres() {
        assert_eq!(processed_unit("crankshaftTorqueVariant[2]"), "N.m");
        assert_eq!(processed_unit("torque.oilPump"), "N.m");
        assert_eq!(processed_unit("relativeDeviation"), "");
        assert!(wants_mdf(Path::new("run.MF4")) && !wants_mdf(Path::new("run.csv")));
    }
}
