//! The table readers: loss maps, the converter curve and the residual curve.

use crankcheck::table::csv::{
    parse_converter, parse_loss_map, parse_residual, write_converter, write_loss_map,
    write_residual,
};
use crankcheck::table::{Curve, LossMap};

/// Whether two axis points agree up to the rounding of the unit conversions (°C↔K, rpm↔rad/s).
fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-9 * x.abs().max(1.0)
}

/// `parse_loss_map` on the bytes as text; a map it accepts must be written by
/// `write_loss_map` as text that parses back to the same gears, the same values bit for bit
/// and the same axis points up to the unit conversions.
pub fn loss_map(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(map) = parse_loss_map("fuzz.csv", text) else {
        return;
    };
    let written = write_loss_map(&map);
    let again = parse_loss_map("written.csv", &written)
        .unwrap_or_else(|e| panic!("a parsed loss map, written back, is refused: {e}"));
    assert_same_map(&map, &again);
}

/// Panics unless `b` has the gears, values and axes of `a` (axes up to unit conversions).
fn assert_same_map(a: &LossMap, b: &LossMap) {
    let gears: Vec<i32> = a.gears().collect();
    assert_eq!(gears, b.gears().collect::<Vec<_>>(), "gears differ");
    for gear in gears {
        let (ta, tb) = match (a.table(gear), b.table(gear)) {
            (Ok(ta), Ok(tb)) => (ta, tb),
            _ => panic!("gear {gear} is listed but has no table"),
        };
        assert_eq!(ta.values(), tb.values(), "gear {gear}: values differ");
        for (d, (xa, xb)) in ta.axes().iter().zip(tb.axes()).enumerate() {
            assert_eq!(
                xa.points().len(),
                xb.points().len(),
                "gear {gear}: axis {d} length"
            );
            for (x, y) in xa.points().iter().zip(xb.points()) {
                assert!(
                    close(*x, *y),
                    "gear {gear}: axis {d} point {x} came back as {y}"
                );
            }
        }
    }
}

/// Panics unless `b` has the points of `a` (x up to unit conversions, y bit for bit).
fn assert_same_curve(a: &Curve, b: &Curve) {
    assert_eq!(a.y(), b.y(), "curve values differ");
    assert_eq!(a.x().len(), b.x().len(), "curve lengths differ");
    for (x, y) in a.x().iter().zip(b.x()) {
        assert!(close(*x, *y), "curve point {x} came back as {y}");
    }
}

/// `parse_converter` on the bytes as text; an accepted curve written back parses the same.
pub fn converter_curve(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(curve) = parse_converter("fuzz.csv", text) else {
        return;
    };
    let again = parse_converter("written.csv", &write_converter(&curve))
        .unwrap_or_else(|e| panic!("a parsed converter curve, written back, is refused: {e}"));
    assert_same_curve(&curve, &again);
}

/// `parse_residual` on the bytes as text; an accepted curve written back parses the same.
pub fn residual_curve(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(curve) = parse_residual("fuzz.csv", text) else {
        return;
    };
    let again = parse_residual("written.csv", &write_residual(&curve))
        .unwrap_or_else(|e| panic!("a parsed residual curve, written back, is refused: {e}"));
    assert_same_curve(&curve, &again);
}
