//! Channel conversions (CC blocks): raw value → physical value.
//!
//! Supported: identity (0), linear (1), rational (2), algebraic (3, the formula language of
//! [`crate::formula`]), value → value with interpolation (4) and without (5, the nearest key,
//! the lower one on a tie), value range → value (6), value → text (7) and value range → text
//! (8). A text result becomes a number by [`text_number`]. Text → value/text and bitfield
//! conversions (9–11) are refused: they do not give numbers from numeric records.

use crate::block::BlockFile;
use crate::error::{MdfError, Result};
use crate::formula::Formula;

/// How deep conversions may nest (a value-to-text entry that is itself a conversion).
const MAX_NESTING: usize = 4;

/// A conversion's result for one table entry or default.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A number (a text that reads as one, or a nested conversion's constant).
    Number(f64),
    /// A text that is not a number: a sample that hits it is an error naming the text.
    Text(String),
    /// A nested conversion applied to the raw value.
    Nested(Box<Conversion>),
    /// No text given (link 0 or an empty text): the sample is invalid.
    Invalid,
}

/// A parsed conversion.
#[derive(Debug, Clone, PartialEq)]
pub enum Conversion {
    Identity,
    Linear {
        offset: f64,
        factor: f64,
    },
    Rational([f64; 6]),
    Algebraic(Formula),
    /// Keys ascending, with values.
    TableInterp {
        keys: Vec<f64>,
        values: Vec<f64>,
    },
    TableNearest {
        keys: Vec<f64>,
        values: Vec<f64>,
    },
    /// `[lower, upper]` ranges → value, the default last; `inclusive` for integer raw values.
    RangeValue {
        ranges: Vec<(f64, f64, f64)>,
        default: f64,
        inclusive: bool,
    },
    ValueText {
        keys: Vec<f64>,
        targets: Vec<Target>,
        default: Target,
    },
    RangeText {
        ranges: Vec<(f64, f64, Target)>,
        default: Target,
        inclusive: bool,
    },
}

/// What converting one raw value gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Converted<'a> {
    Value(f64),
    Text(&'a str),
    Invalid,
}

impl Conversion {
    /// Reads the CC block at `offset` (0: identity). `integer_raw`: the channel's raw values are
    /// integers (range ends are then inclusive).
    pub fn read(file: &mut BlockFile, offset: u64, integer_raw: bool) -> Result<Conversion> {
        Self::read_nested(file, offset, integer_raw, 0)
    }

    fn read_nested(
        file: &mut BlockFile,
        offset: u64,
        integer_raw: bool,
        depth: usize,
    ) -> Result<Conversion> {
        if offset == 0 {
            return Ok(Conversion::Identity);
        }
        if depth > MAX_NESTING {
            return Err(MdfError::block(
                &file.path,
                offset,
                format!("conversions nested deeper than {MAX_NESTING} (a cycle?)"),
            ));
        }
        let block = file.block(offset, &[b"CC"])?;
        let path = file.path.clone();
        let cc_type = block.u8_at(&path, 0)?;
        let ref_count = block.u16_at(&path, 4)? as usize;
        let val_count = block.u16_at(&path, 6)? as usize;
        let mut vals = Vec::with_capacity(val_count);
        for k in 0..val_count {
            vals.push(block.f64_at(&path, 24 + 8 * k)?);
        }
        let refs: Vec<u64> = (0..ref_count).map(|k| block.link(4 + k)).collect();
        let short = |needed: usize| {
            MdfError::block(
                &path,
                offset,
                format!("conversion type {cc_type} needs {needed} values, has {val_count}"),
            )
        };
        let conversion = match cc_type {
            0 => Conversion::Identity,
            1 => {
                if vals.len() < 2 {
                    return Err(short(2));
                }
                Conversion::Linear {
                    offset: vals[0],
                    factor: vals[1],
                }
            }
            2 => {
                let p: [f64; 6] = vals
                    .get(..6)
                    .and_then(|v| v.try_into().ok())
                    .ok_or_else(|| short(6))?;
                Conversion::Rational(p)
            }
            3 => {
                let text = file.text(refs.first().copied().unwrap_or(0))?;
                let formula = Formula::parse(&text).map_err(|message| {
                    MdfError::block(
                        &path,
                        offset,
                        format!("algebraic formula `{text}`: {message}"),
                    )
                })?;
                Conversion::Algebraic(formula)
            }
            4 | 5 => {
                let (keys, values) = pairs(&vals);
                check_ascending(&path, offset, &keys)?;
                if keys.is_empty() {
                    return Err(short(2));
                }
                if cc_type == 4 {
                    Conversion::TableInterp { keys, values }
                } else {
                    Conversion::TableNearest { keys, values }
                }
            }
            6 => {
                if vals.len() % 3 != 1 {
                    return Err(short(3 * (vals.len() / 3) + 1));
                }
                let n = vals.len() / 3;
                Conversion::RangeValue {
                    ranges: (0..n)
                        .map(|k| (vals[3 * k], vals[3 * k + 1], vals[3 * k + 2]))
                        .collect(),
                    default: vals[3 * n],
                    inclusive: integer_raw,
                }
            }
            7 | 8 => Self::text_table(file, offset, cc_type, vals, &refs, integer_raw, depth)?,
            other => {
                let kind = match other {
                    9 => "text to value",
                    10 => "text to text",
                    11 => "bitfield text",
                    _ => "unknown",
                };
                return Err(MdfError::block(
                    &path,
                    offset,
                    format!(
                        "conversion type {other} ({kind}) does not give numbers from numeric records"
                    ),
                ));
            }
        };
        Ok(conversion)
    }

    /// A value-to-text (7) or value-range-to-text (8) table: `vals` are the keys (or the
    /// range ends), `refs` one entry per key or range plus the default.
    #[allow(clippy::too_many_arguments)]
    fn text_table(
        file: &mut BlockFile,
        offset: u64,
        cc_type: u8,
        vals: Vec<f64>,
        refs: &[u64],
        integer_raw: bool,
        depth: usize,
    ) -> Result<Conversion> {
        let n = if cc_type == 7 {
            vals.len()
        } else {
            vals.len() / 2
        };
        if refs.len() != n + 1 {
            let kind = if cc_type == 7 {
                "value-to-text with"
            } else {
                "range-to-text with"
            };
            let what = if cc_type == 7 { "keys" } else { "ranges" };
            return Err(MdfError::block(
                &file.path,
                offset,
                format!(
                    "{kind} {n} {what} needs {} references, has {}",
                    n + 1,
                    refs.len()
                ),
            ));
        }
        let mut targets = Vec::with_capacity(n);
        for &r in &refs[..n] {
            targets.push(Self::target(file, r, integer_raw, depth)?);
        }
        let default = Self::target(file, refs[n], integer_raw, depth)?;
        if cc_type == 7 {
            return Ok(Conversion::ValueText {
                keys: vals,
                targets,
                default,
            });
        }
        let ranges = targets
            .into_iter()
            .enumerate()
            .map(|(k, t)| (vals[2 * k], vals[2 * k + 1], t))
            .collect();
        Ok(Conversion::RangeText {
            ranges,
            default,
            inclusive: integer_raw,
        })
    }

    /// A value-to-text entry: a TX text, a nested CC, or nothing.
    fn target(
        file: &mut BlockFile,
        offset: u64,
        integer_raw: bool,
        depth: usize,
    ) -> Result<Target> {
        if offset == 0 {
            return Ok(Target::Invalid);
        }
        let header = file.header(offset)?;
        if header.id == *b"CC" {
            let nested = Self::read_nested(file, offset, integer_raw, depth + 1)?;
            return Ok(Target::Nested(Box::new(nested)));
        }
        let text = file.text(offset)?;
        if text.trim().is_empty() {
            return Ok(Target::Invalid);
        }
        Ok(match text_number(&text) {
            Some(value) => Target::Number(value),
            None => Target::Text(text),
        })
    }

    /// Whether the conversion gives a number for every raw value (no text entries).
    pub fn is_numeric(&self) -> bool {
        !matches!(
            self,
            Conversion::ValueText { .. } | Conversion::RangeText { .. }
        )
    }

    /// Converts one raw value.
    pub fn apply(&self, x: f64) -> Converted<'_> {
        match self {
            Conversion::Identity => Converted::Value(x),
            Conversion::Linear { offset, factor } => Converted::Value(offset + factor * x),
            Conversion::Rational(p) => Converted::Value(
                (p[0] * x * x + p[1] * x + p[2]) / (p[3] * x * x + p[4] * x + p[5]),
            ),
            Conversion::Algebraic(formula) => Converted::Value(formula.eval(x)),
            Conversion::TableInterp { keys, values } => Converted::Value(interp(keys, values, x)),
            Conversion::TableNearest { keys, values } => Converted::Value(nearest(keys, values, x)),
            Conversion::RangeValue {
                ranges,
                default,
                inclusive,
            } => Converted::Value(
                ranges
                    .iter()
                    .find(|(lo, hi, _)| in_range(x, *lo, *hi, *inclusive))
                    .map_or(*default, |r| r.2),
            ),
            Conversion::ValueText {
                keys,
                targets,
                default,
            } => {
                let target = keys
                    .iter()
                    .position(|&k| k == x)
                    .map_or(default, |k| &targets[k]);
                target.apply(x)
            }
            Conversion::RangeText {
                ranges,
                default,
                inclusive,
            } => {
                let target = ranges
                    .iter()
                    .find(|(lo, hi, _)| in_range(x, *lo, *hi, *inclusive))
                    .map_or(default, |r| &r.2);
                target.apply(x)
            }
        }
    }
}

impl Target {
    fn apply(&self, x: f64) -> Converted<'_> {
        match self {
            Target::Number(v) => Converted::Value(*v),
            Target::Text(t) => Converted::Text(t),
            Target::Nested(c) => c.apply(x),
            Target::Invalid => Converted::Invalid,
        }
    }
}

/// The number a conversion's text stands for: the text as a decimal number (`"3"`, `"-1"`,
/// `"2.5"`), or a two-state word: `closed`, `locked`, `on`, `true`, `active`, `engaged` → 1;
/// `open`, `unlocked`, `off`, `false`, `inactive`, `disengaged` → 0 (trimmed, any case).
/// Any other text is not a number.
pub fn text_number(text: &str) -> Option<f64> {
    let t = text.trim();
    if let Ok(v) = t.parse::<f64>()
        && v.is_finite()
    {
        return Some(v);
    }
    let lower = t.to_ascii_lowercase();
    const ONE: [&str; 6] = ["closed", "locked", "on", "true", "active", "engaged"];
    const ZERO: [&str; 6] = ["open", "unlocked", "off", "false", "inactive", "disengaged"];
    if ONE.contains(&lower.as_str()) {
        Some(1.0)
    } else if ZERO.contains(&lower.as_str()) {
        Some(0.0)
    } else {
        None
    }
}

fn in_range(x: f64, lo: f64, hi: f64, inclusive: bool) -> bool {
    lo <= x && (x < hi || (inclusive && x == hi))
}

fn pairs(vals: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = vals.len() / 2;
    (
        (0..n).map(|k| vals[2 * k]).collect(),
        (0..n).map(|k| vals[2 * k + 1]).collect(),
    )
}

fn check_ascending(path: &std::path::Path, offset: u64, keys: &[f64]) -> Result<()> {
    match keys.windows(2).position(|w| w[1] < w[0] || w[0].is_nan()) {
        Some(k) => Err(MdfError::block(
            path,
            offset,
            format!(
                "table keys must ascend: key {} = {} follows {}",
                k + 1,
                keys[k + 1],
                keys[k]
            ),
        )),
        None => Ok(()),
    }
}

/// Linear interpolation in an ascending table, clamped to its end values.
fn interp(keys: &[f64], values: &[f64], x: f64) -> f64 {
    let n = keys.len();
    if x <= keys[0] {
        return values[0];
    }
    if x >= keys[n - 1] {
        return values[n - 1];
    }
    let i = keys.partition_point(|&k| k <= x) - 1;
    let slope = (values[i + 1] - values[i]) / (keys[i + 1] - keys[i]);
    values[i] + slope * (x - keys[i])
}

/// The value of the nearest key (the lower on a tie), clamped to the table's ends.
fn nearest(keys: &[f64], values: &[f64], x: f64) -> f64 {
    let n = keys.len();
    let upper = keys.partition_point(|&k| k < x).min(n - 1);
    let lower = upper.saturating_sub(1);
    if (x - keys[upper]).abs() >= (x - keys[lower]).abs() {
        values[lower]
    } else {
        values[upper]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_and_rational_by_hand() {
        let c = Conversion::Linear {
            offset: -40.0,
            factor: 0.5,
        };
        assert_eq!(c.apply(100.0), Converted::Value(10.0));
        // (x² + 0x + 0) / (0x² + 0x + 2) at x = 3: 4.5.
        let r = Conversion::Rational([1.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
        assert_eq!(r.apply(3.0), Converted::Value(4.5));
    }

    #[test]
    fn tables_interpolate_or_take_the_nearest_key() {
        let (keys, values) = (vec![0.0, 10.0, 20.0], vec![0.0, 100.0, 400.0]);
        let i = Conversion::TableInterp {
            keys: keys.clone(),
            values: values.clone(),
        };
        assert_eq!(i.apply(15.0), Converted::Value(250.0));
        assert_eq!(i.apply(-5.0), Converted::Value(0.0));
        assert_eq!(i.apply(25.0), Converted::Value(400.0));
        let n = Conversion::TableNearest { keys, values };
        assert_eq!(n.apply(14.0), Converted::Value(100.0));
        assert_eq!(n.apply(16.0), Converted::Value(400.0));
        // A tie takes the lower key.
        assert_eq!(n.apply(15.0), Converted::Value(100.0));
        assert_eq!(n.apply(99.0), Converted::Value(400.0));
    }

    #[test]
    fn texts_become_numbers_by_the_rule() {
        assert_eq!(text_number(" 3 "), Some(3.0));
        assert_eq!(text_number("Closed"), Some(1.0));
        assert_eq!(text_number("open"), Some(0.0));
        assert_eq!(text_number("SNA"), None);
        let c = Conversion::ValueText {
            keys: vec![0.0, 1.0],
            targets: vec![Target::Number(0.0), Target::Text("SNA".into())],
            default: Target::Invalid,
        };
        assert_eq!(c.apply(0.0), Converted::Value(0.0));
        assert_eq!(c.apply(1.0), Converted::Text("SNA"));
        assert_eq!(c.apply(7.0), Converted::Invalid);
    }

    #[test]
    fn ranges_exclude_the_upper_end_of_float_raw_values() {
        let c = Conversion::RangeValue {
            ranges: vec![(0.0, 10.0, 1.0)],
            default: -1.0,
            inclusive: false,
        };
        assert_eq!(c.apply(10.0), Converted::Value(-1.0));
        let c = Conversion::RangeValue {
            ranges: vec![(0.0, 10.0, 1.0)],
            default: -1.0,
            inclusive: true,
        };
        assert_eq!(c.apply(10.0), Converted::Value(1.0));
    }
}
