//! Single-sided amplitude spectrum of a uniformly sampled signal, to choose the filter cutoff
//! (the thesis's Fig. 12).
//!
//! With `N` samples `x_n` at `f_s`, the mean `x̄` removed and a window `w_n`
//! (rectangular `w_n = 1`, or periodic Hann `w_n = ½(1 − cos(2πn/N))`):
//!
//! ```text
//! X_k = Σ_n (x_n − x̄)·w_n·e^(−j2πkn/N),     f_k = k·f_s/N,   k = 0 … ⌊N/2⌋
//! G   = (1/N)·Σ_n w_n                         (coherent gain: 1 rectangular, ½ Hann)
//! A_k = c_k·|X_k| / (N·G),   c_k = 1 for k = 0 and (N even) k = N/2, else c_k = 2
//! ```
//!
//! so a sine `A·sin(2πf t + φ)` whose frequency falls on a bin shows amplitude `A` at that bin
//! (with either window); off a bin the rectangular window spreads it over neighbouring bins
//! (picket-fence loss down to 64 %, Hann: down to 85 %). Amplitudes carry the signal's unit.
//! The transform is `realfft`'s real-to-complex FFT.

use realfft::RealFftPlanner;
use thiserror::Error;

/// Why a spectrum could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpectrumError {
    /// Fewer than two samples.
    #[error("a spectrum needs at least 2 samples, got {len}")]
    TooShort { len: usize },
    /// The sample rate is not a positive finite number.
    #[error("sample rate must be a positive finite number of Hz, got {sample_rate_hz} Hz")]
    InvalidSampleRate { sample_rate_hz: f64 },
    /// A sample is NaN or infinite.
    #[error("sample {index} is not finite ({value})")]
    NonFinite { index: usize, value: f64 },
    /// The FFT failed (internal).
    #[error("FFT failed: {0}")]
    Fft(String),
}

/// The window applied before the transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Window {
    /// No window (`w_n = 1`).
    Rectangular,
    /// Periodic Hann window `½(1 − cos(2πn/N))`.
    #[default]
    Hann,
}

/// A single-sided amplitude spectrum: `amplitude[k]` at `frequency_hz[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Bin frequencies `k·f_s/N` [Hz], `k = 0 … ⌊N/2⌋`.
    pub frequency_hz: Vec<f64>,
    /// Amplitudes in the unit of the signal.
    pub amplitude: Vec<f64>,
}

impl Spectrum {
    /// The bin with the largest amplitude above `min_frequency_hz`, as `(frequency, amplitude)`
    /// (the first one on ties); `None` when no bin lies above it.
    pub fn peak_above(&self, min_frequency_hz: f64) -> Option<(f64, f64)> {
        let mut best: Option<(f64, f64)> = None;
        for (&f, &a) in self.frequency_hz.iter().zip(&self.amplitude) {
            if f > min_frequency_hz && best.is_none_or(|(_, ba)| a > ba) {
                best = Some((f, a));
            }
        }
        best
    }
}

/// The single-sided amplitude spectrum of `x` sampled at `sample_rate_hz` (see the module
/// documentation for the normalization).
pub fn amplitude_spectrum(
    x: &[f64],
    sample_rate_hz: f64,
    window: Window,
) -> Result<Spectrum, SpectrumError> {
    let n = x.len();
    if n < 2 {
        return Err(SpectrumError::TooShort { len: n });
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(SpectrumError::InvalidSampleRate { sample_rate_hz });
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(SpectrumError::NonFinite {
            index,
            value: x[index],
        });
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let weights: Vec<f64> = (0..n)
        .map(|i| match window {
            Window::Rectangular => 1.0,
            Window::Hann => 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()),
        })
        .collect();
    let weight_sum: f64 = weights.iter().sum();

    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut input = fft.make_input_vec();
    for ((slot, &v), &w) in input.iter_mut().zip(x).zip(&weights) {
        *slot = (v - mean) * w;
    }
    let mut output = fft.make_output_vec();
    fft.process(&mut input, &mut output)
        .map_err(|e| SpectrumError::Fft(e.to_string()))?;

    let frequency_hz = (0..output.len())
        .map(|k| k as f64 * sample_rate_hz / n as f64)
        .collect();
    let amplitude = output
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let single_sided = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            single_sided * c.norm() / weight_sum
        })
        .collect();
    Ok(Spectrum {
        frequency_hz,
        amplitude,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sine(n: usize, fs: f64, amplitude: f64, f: f64, phase: f64, offset: f64) -> Vec<f64> {
        (0..n)
            .map(|i| offset + amplitude * (2.0 * PI * f * i as f64 / fs + phase).sin())
            .collect()
    }

    #[test]
    fn on_bin_sine_shows_its_amplitude_rectangular() {
        // 1000 samples at 100 Hz: bins every 0.1 Hz; 5 Hz is bin 50.
        let x = sine(1000, 100.0, 2.5, 5.0, 0.4, 30.0);
        let s = amplitude_spectrum(&x, 100.0, Window::Rectangular).unwrap();
        assert_eq!(s.frequency_hz.len(), 501);
        assert!((s.frequency_hz[50] - 5.0).abs() < 1e-12);
        assert!((s.frequency_hz[500] - 50.0).abs() < 1e-12);
        assert!((s.amplitude[50] - 2.5).abs() < 1e-9, "{}", s.amplitude[50]);
        // The offset is removed; no other bin carries energy.
        for (k, a) in s.amplitude.iter().enumerate() {
            if k != 50 {
                assert!(*a < 1e-9, "bin {k}: {a}");
            }
        }
        assert_eq!(
            s.peak_above(0.0),
            Some((s.frequency_hz[50], s.amplitude[50]))
        );
    }

    #[test]
    fn on_bin_sine_with_hann_shows_amplitude_and_half_neighbours() {
        // Hann window: a bin-centred sine leaks into the two neighbouring bins with half its
        // amplitude (the window's spectrum is ½δ₀ − ¼δ₋₁ − ¼δ₊₁, scaled by 1/G = 2).
        let x = sine(800, 200.0, 1.2, 12.5, 1.0, -4.0);
        let s = amplitude_spectrum(&x, 200.0, Window::Hann).unwrap();
        let k = 50; // 12.5 Hz / (200 Hz / 800)
        assert!((s.frequency_hz[k] - 12.5).abs() < 1e-12);
        assert!((s.amplitude[k] - 1.2).abs() < 1e-9);
        assert!((s.amplitude[k - 1] - 0.6).abs() < 1e-9);
        assert!((s.amplitude[k + 1] - 0.6).abs() < 1e-9);
        assert!(s.amplitude[k + 3] < 1e-9);
    }

    #[test]
    fn odd_length_and_nyquist_bin() {
        // N = 5: bins 0, 1, 2 at fs/5 spacing; no Nyquist bin.
        let s = amplitude_spectrum(&[1.0, 2.0, 3.0, 4.0, 5.0], 10.0, Window::Rectangular).unwrap();
        assert_eq!(s.frequency_hz, vec![0.0, 2.0, 4.0]);
        // N = 4, x = [1, −1, 1, −1] (Nyquist sine of amplitude 1): A_2 = |X_2|/N = 4/4.
        let s = amplitude_spectrum(&[1.0, -1.0, 1.0, -1.0], 4.0, Window::Rectangular).unwrap();
        assert!((s.amplitude[2] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_input_is_refused() {
        assert_eq!(
            amplitude_spectrum(&[1.0], 100.0, Window::Hann),
            Err(SpectrumError::TooShort { len: 1 })
        );
        assert!(amplitude_spectrum(&[1.0, 2.0], 0.0, Window::Hann).is_err());
        let e = amplitude_spectrum(&[1.0, f64::NAN, 2.0], 100.0, Window::Hann).unwrap_err();
        assert!(e.to_string().contains("sample 1"), "{e}");
    }
}
