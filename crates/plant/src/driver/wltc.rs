//! The WLTC class 3b speed trace (UN GTR No. 15, 1800 s at 1 Hz), committed as
//! `crates/plant/data/wltc_class3.csv` (`time_s,speed_km_h`, `#` comment lines with the
//! source first) and compiled in: nothing is read at run time.

use crate::PlantError;

/// The committed trace's text.
pub const WLTC_CLASS3_CSV: &str = include_str!("../../data/wltc_class3.csv");
/// Its name in error messages.
const SOURCE_NAME: &str = "crates/plant/data/wltc_class3.csv";

/// A speed trace sampled at 1 Hz from t = 0, linear between the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTrace {
    speeds_m_s: Vec<f64>,
}

fn table_error(line: usize, column: usize, message: String) -> PlantError {
    PlantError::Table {
        source_name: SOURCE_NAME.to_owned(),
        line,
        column,
        message,
    }
}

impl SpeedTrace {
    /// The WLTC class 3b trace.
    pub fn wltc_class3() -> Result<Self, PlantError> {
        Self::parse(WLTC_CLASS3_CSV)
    }

    /// Parses `time_s,speed_km_h` text: comment lines (`#`) first, then the header, then one
    /// row a second from 0 (the times must be 0, 1, 2, …; the speeds finite and ≥ 0).
    pub fn parse(text: &str) -> Result<Self, PlantError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(k, l)| (k + 1, l.trim()))
            .filter(|(_, l)| !l.starts_with('#') && !l.is_empty());
        match lines.next() {
            Some((_, "time_s,speed_km_h")) => {}
            Some((line, other)) => {
                return Err(table_error(
                    line,
                    1,
                    format!("expected the header `time_s,speed_km_h`, got `{other}`"),
                ));
            }
            None => return Err(table_error(1, 1, "no header and no rows".to_owned())),
        }
        let mut speeds_m_s = Vec::new();
        for (line, row) in lines {
            let (time, speed) = row.split_once(',').ok_or_else(|| {
                table_error(
                    line,
                    1,
                    format!("expected `time_s,speed_km_h`, got `{row}`"),
                )
            })?;
            let expected_time = speeds_m_s.len() as f64;
            match time.trim().parse::<f64>() {
                Ok(t) if t == expected_time => {}
                _ => {
                    return Err(table_error(
                        line,
                        1,
                        format!("time_s: expected {expected_time}, got `{time}`"),
                    ));
                }
            }
            match speed.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => speeds_m_s.push(v / 3.6),
                _ => {
                    return Err(table_error(
                        line,
                        time.len() + 2,
                        format!("speed_km_h: expected a finite number >= 0, got `{speed}`"),
                    ));
                }
            }
        }
        if speeds_m_s.len() < 2 {
            return Err(table_error(1, 1, "fewer than two rows".to_owned()));
        }
        Ok(Self { speeds_m_s })
    }

    /// The trace's length \[s\].
    pub fn duration_s(&self) -> f64 {
        (self.speeds_m_s.len() - 1) as f64
    }

    /// The speed [m/s] and the acceleration [m/s²] (the slope of the segment) at `t_s`;
    /// before the start and after the end the end values and no acceleration.
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let last = self.speeds_m_s.len() - 1;
        if t_s.is_nan() || t_s <= 0.0 {
            return (self.speeds_m_s[0], 0.0);
        }
        if t_s >= last as f64 {
            return (self.speeds_m_s[last], 0.0);
        }
        let k = t_s.floor() as usize;
        let (v0, v1) = (self.speeds_m_s[k], self.speeds_m_s[k + 1]);
        let slope = v1 - v0;
        (v0 + slope * (t_s - k as f64), slope)
    }

    /// The samples [m/s].
    pub fn speeds_m_s(&self) -> &[f64] {
        &self.speeds_m_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_trace_has_the_published_distance_and_maximum() {
        let trace = SpeedTrace::wltc_class3().unwrap();
        assert_eq!(trace.duration_s(), 1800.0);
        // Distance by the trapezoidal rule (the ends are 0): 23.266 km; GTR No. 15 gives
        // 23.27 km for class 3b. Maximum 131.3 km/h.
        let distance_km: f64 = trace.speeds_m_s().iter().sum::<f64>() / 1000.0;
        assert!((distance_km - 23.27).abs() < 0.005, "{distance_km}");
        let max_km_h = trace.speeds_m_s().iter().fold(0.0f64, |m, &v| m.max(v)) * 3.6;
        assert!((max_km_h - 131.3).abs() < 1e-9, "{max_km_h}");
        // The four phases end at standstill: 589, 1022, 1477, 1800 s.
        for t in [589.0, 1022.0, 1477.0, 1800.0] {
            assert_eq!(trace.at(t).0, 0.0, "{t}");
        }
    }

    #[test]
    fn interpolation_and_slope() {
        let trace = SpeedTrace::parse("# c\ntime_s,speed_km_h\n0,0\n1,3.6\n2,10.8\n").unwrap();
        assert_eq!(trace.at(0.5), (0.5, 1.0));
        let (v, a) = trace.at(1.25);
        assert!((v - 1.5).abs() < 1e-12 && (a - 2.0).abs() < 1e-12);
        assert_eq!(trace.at(5.0), (3.0, 0.0));
        assert_eq!(trace.at(-1.0), (0.0, 0.0));
    }

    #[test]
    fn bad_rows_are_named_by_line_and_column() {
        let err = SpeedTrace::parse("time_s,speed_km_h\n0,0\n2,1\n").unwrap_err();
        assert!(
            matches!(&err, PlantError::Table { line: 3, column: 1, message, .. }
                if message.contains("expected 1")),
            "{err}"
        );
        let err = SpeedTrace::parse("time_s,speed_km_h\n0,0\n1,-4\n").unwrap_err();
        assert!(
            matches!(
                &err,
                PlantError::Table {
                    line: 3,
                    column: 3,
                    ..
                }
            ),
            "{err}"
        );
        let err = SpeedTrace::parse("# only\ntime,v\n").unwrap_err();
        assert!(matches!(&err, PlantError::Table { line: 2, .. }), "{err}");
    }
}
