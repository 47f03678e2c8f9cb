//! The transcendental functions of the plant, from the `libm` crate (a pure-Rust port of
//! musl's libm) instead of the platform's C library: glibc and the Windows C runtime round
//! `exp`, `pow`, `tanh`, `sin`, … differently in the last bit, and the plant's results must be
//! the same bits on every platform (its Linux and Windows FMUs are compared bit for bit).
//! `sqrt` and `powi` need no replacement: they are exact or plain multiplications.

/// `e^x`.
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `e^x − 1`, accurate for small `x`.
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// `xʸ`.
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// The natural logarithm.
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// The decimal logarithm.
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// `√(x² + y²)` without overflow.
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}
