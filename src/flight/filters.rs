//! The washout's filters: second-order biquads from the `biquad` crate (bilinear
//! transform with prewarping at the corner), a pass-through where a design is
//! degenerate, and a first-order high-pass as one less its low-pass.

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type};

/// A biquad from the `biquad` crate, or a pass-through where the design is degenerate.
#[derive(Clone, Copy, Debug)]
pub struct Filter(Option<DirectForm2Transposed<f64>>);

impl Filter {
    pub(super) fn design(kind: Type<f64>, fs_hz: f64, corner_hz: f64, q: f64) -> Self {
        let coefficients =
            Coefficients::<f64>::from_params(kind, fs_hz.hz(), corner_hz.hz(), q).ok();
        Self(coefficients.map(DirectForm2Transposed::<f64>::new))
    }

    /// Second-order high-pass s²/(s² + 2ζωs + ω²).
    pub fn high_pass_2(fs_hz: f64, corner_hz: f64, damping: f64) -> Self {
        Self::design(Type::HighPass, fs_hz, corner_hz, 1.0 / (2.0 * damping))
    }

    /// Second-order low-pass ω²/(s² + 2ζωs + ω²).
    pub fn low_pass_2(fs_hz: f64, corner_hz: f64, damping: f64) -> Self {
        Self::design(Type::LowPass, fs_hz, corner_hz, 1.0 / (2.0 * damping))
    }

    /// First-order low-pass ω/(s + ω).
    pub fn low_pass_1(fs_hz: f64, corner_hz: f64) -> Self {
        Self::design(Type::SinglePoleLowPass, fs_hz, corner_hz, 0.5)
    }

    /// One sample.
    pub fn run(&mut self, x: f64) -> f64 {
        match &mut self.0 {
            Some(f) => f.run(x),
            None => x,
        }
    }
}

/// First-order high-pass s/(s + ω), as 1 − its low-pass.
#[derive(Clone, Copy, Debug)]
pub struct HighPass1(Filter);

impl HighPass1 {
    /// At `corner_hz`, sampled at `fs_hz`.
    pub fn new(fs_hz: f64, corner_hz: f64) -> Self {
        Self(Filter::low_pass_1(fs_hz, corner_hz))
    }

    /// One sample.
    pub fn run(&mut self, x: f64) -> f64 {
        x - self.0.run(x)
    }
}
