//! SVG plots from plain slices (plotters' SVG backend; text is left to the SVG viewer's fonts,
//! so no system font is needed to draw).
//!
//! A figure is a vertical stack of panels sharing one x axis, like the thesis's Figures 21–26
//! (torques above, speeds and temperatures below). Non-finite samples break a line instead of
//! drawing to infinity; long signals are thinned to at most [`MAX_POINTS`] points per series by
//! keeping each bucket's minimum and maximum, so peaks survive.

use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Points per series above which a line is thinned.
pub const MAX_POINTS: usize = 4000;

/// An error while drawing a figure (the figure is skipped; nothing else is lost).
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw the figure: {message}")]
pub struct PlotError {
    pub path: PathBuf,
    pub message: String,
}

/// The thesis's colours: red, blue, green, yellow, cyan, black.
pub mod colors {
    use plotters::style::RGBColor;
    pub const RED: RGBColor = RGBColor(0xd6, 0x27, 0x28);
    pub const BLUE: RGBColor = RGBColor(0x1f, 0x4e, 0xd8);
    pub const GREEN: RGBColor = RGBColor(0x2c, 0xa0, 0x2c);
    pub const YELLOW: RGBColor = RGBColor(0xe0, 0xb0, 0x00);
    pub const CYAN: RGBColor = RGBColor(0x17, 0xbe, 0xcf);
    pub const BLACK: RGBColor = RGBColor(0, 0, 0);
    pub const GREY: RGBColor = RGBColor(0x88, 0x88, 0x88);
    pub const MAGENTA: RGBColor = RGBColor(0xb0, 0x3a, 0xb0);
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    /// A thin dashed-looking line (drawn thinner and lighter) for limits such as ±5 %.
    Limit,
    Points,
}

/// One named series of a panel (an empty name keeps it out of the legend).
#[derive(Debug, Clone)]
pub struct Series<'a> {
    pub name: String,
    pub x: &'a [f64],
    pub y: Vec<f64>,
    pub color: RGBColor,
    pub style: Style,
}

impl<'a> Series<'a> {
    pub fn line(name: &str, x: &'a [f64], y: Vec<f64>, color: RGBColor) -> Self {
        Series {
            name: name.to_string(),
            x,
            y,
            color,
            style: Style::Line,
        }
    }

    pub fn with_style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }
}

/// One panel: a title, an axis label and its series.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
}

/// Draws `panels` stacked vertically into the SVG file `path`.
pub fn figure(path: &Path, x_label: &str, panels: &[Panel<'_>]) -> Result<(), PlotError> {
    let error = |message: String| PlotError {
        path: path.to_path_buf(),
        message,
    };
    if panels.is_empty() {
        return Err(error("no panel to draw".to_string()));
    }
    let height = 380 * panels.len() as u32;
    let root = SVGBackend::new(path, (1100, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(e.to_string()))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        draw_panel(area, x_label, panel).map_err(error)?;
    }
    root.present().map_err(|e| error(e.to_string()))?;
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    x_label: &str,
    panel: &Panel<'_>,
) -> Result<(), String> {
    let (x_range, y_range) = ranges(panel)
        .ok_or_else(|| format!("panel `{}` has no finite sample to draw", panel.title))?;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(64)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&panel.y_label)
        .light_line_style(RGBColor(0xee, 0xee, 0xee))
        .draw()
        .map_err(|e| e.to_string())?;
    for series in &panel.series {
        let color = series.color;
        let legend_color = color;
        match series.style {
            Style::Points => {
                let points = finite_points(series.x, &series.y);
                let drawn = chart
                    .draw_series(
                        points
                            .into_iter()
                            .map(|p| Circle::new(p, 2, color.mix(0.5).filled())),
                    )
                    .map_err(|e| e.to_string())?;
                if !series.name.is_empty() {
                    drawn
                        .label(&series.name)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, legend_color.filled()));
                }
            }
            Style::Line | Style::Limit => {
                let style = if series.style == Style::Limit {
                    ShapeStyle::from(color.mix(0.8)).stroke_width(1)
                } else {
                    ShapeStyle::from(color).stroke_width(2)
                };
                let segments = segments(series.x, &series.y);
                let mut first = true;
                for segment in segments {
                    let drawn = chart
                        .draw_series(LineSeries::new(thin(&segment), style))
                        .map_err(|e| e.to_string())?;
                    if first && !series.name.is_empty() {
                        drawn.label(&series.name).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], style)
                        });
                        first = false;
                    }
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The x and y ranges covering every finite sample of a panel (y padded by 5 %).
fn ranges(panel: &Panel<'_>) -> Option<(std::ops::Range<f64>, std::ops::Range<f64>)> {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for series in &panel.series {
        for (&xi, &yi) in series.x.iter().zip(&series.y) {
            if xi.is_finite() && yi.is_finite() {
                x = (x.0.min(xi), x.1.max(xi));
                y = (y.0.min(yi), y.1.max(yi));
            }
        }
    }
    if !(x.0.is_finite() && y.0.is_finite()) {
        return None;
    }
    if x.1 <= x.0 {
        x = (x.0 - 0.5, x.0 + 0.5);
    }
    let pad = if y.1 > y.0 {
        0.05 * (y.1 - y.0)
    } else {
        0.5_f64.max(0.05 * y.0.abs())
    };
    Some((x.0..x.1, (y.0 - pad)..(y.1 + pad)))
}

fn finite_points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect()
}

/// Runs of consecutive finite points.
fn segments(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut current = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            current.push((a, b));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// Thins a polyline to about [`MAX_POINTS`] points keeping each bucket's extremes in order.
fn thin(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS {
        return points.to_vec();
    }
    let buckets = MAX_POINTS / 2;
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 1);
    for chunk in points.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = k;
            }
            if p.1 > chunk[hi].1 {
                hi = k;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_break_at_non_finite() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY];
        assert_eq!(
            segments(&x, &y),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
    }

    #[test]
    fn thinning_keeps_extremes() {
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|k| (k as f64, if k == 5_001 { 100.0 } else { (k % 7) as f64 }))
            .collect();
        let thinned = thin(&points);
        assert!(thinned.len() <= MAX_POINTS + 1);
        assert!(thinned.contains(&(5_001.0, 100.0)));
        assert!(thinned.windows(2).all(|w| w[1].0 > w[0].0));
    }

    #[test]
    fn draws_an_svg_with_the_series_names() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("f.svg");
        let x = [0.0, 1.0, 2.0];
        figure(
            &path,
            "time [s]",
            &[Panel {
                title: "Torques".to_string(),
                y_label: "N·m".to_string(),
                series: vec![
                    Series::line("reference", &x, vec![1.0, 2.0, 3.0], colors::BLACK),
                    Series::line("processed", &x, vec![1.0, f64::NAN, 2.5], colors::BLUE),
                ],
            }],
        )
        .expect("drawn");
        let svg = std::fs::read_to_string(&path).expect("written");
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("reference") && svg.contains("processed"));
    }

    #[test]
    fn a_panel_without_data_is_an_error() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("f.svg");
        let x = [0.0];
        let error = figure(
            &path,
            "t",
            &[Panel {
                title: "empty".to_string(),
                y_label: String::new(),
                series: vec![Series::line("nan", &x, vec![f64::NAN], colors::RED)],
            }],
        )
        .unwrap_err();
        assert!(error.to_string().contains("no finite sample"));
    }
}
