//! The record's noise as the fit models it: per channel an AR(1) (spread and lag-one
//! correlation, the sensor's 50 Hz pole sampled at the DAQ's rate), measured on a
//! residual or predicted from the sensor preset, and an encoder's its quantisation;
//! the whitening of a residual by it and the Fisher information of whitened
//! derivatives.

use nalgebra::DMatrix;

use crate::sensor::imu::ImuSpec;

/// The noise of one channel: AR(1) of spread `sigma` and lag-one correlation `rho`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ChannelNoise {
    /// Standard deviation (m/s² or rad/s).
    pub sigma: f64,
    /// Correlation of neighbouring samples.
    pub rho: f64,
}

/// Per channel: the sensor's six in [`super::AXES`] order, then the record's encoder
/// logs in [`Data::encoders`](super::Data::encoders)' order.
pub type Noise = Vec<ChannelNoise>;

/// Per channel ([`Noise`]'s order), one value per sample.
pub type Channels = Vec<Vec<f64>>;

/// The noise of an encoder that reads in counts of `resolution`: its rounding, white,
/// uniform over one count.
pub fn quantisation(resolution: f64) -> ChannelNoise {
    ChannelNoise {
        sigma: resolution / 12f64.sqrt(),
        rho: 0.0,
    }
}

/// Every channel of `x` whitened by its noise, one after another.
pub(super) fn whitened(x: &Channels, noise: &Noise) -> Vec<f64> {
    debug_assert_eq!(x.len(), noise.len(), "a noise per channel");
    x.iter()
        .zip(noise)
        .flat_map(|(r, &n)| whiten(r, n).collect::<Vec<_>>())
        .collect()
}

/// The whitened sum of squares of `x`.
pub(super) fn chi2(x: &Channels, noise: &Noise) -> f64 {
    debug_assert_eq!(x.len(), noise.len(), "a noise per channel");
    x.iter()
        .zip(noise)
        .map(|(r, &n)| whiten(r, n).map(|e| e * e).sum::<f64>())
        .sum()
}

/// `r` whitened by `noise`: e_k = (r_k − ρ r_{k−1}) / (σ √(1 − ρ²)), e_0 = r_0 / σ.
pub(super) fn whiten(r: &[f64], noise: ChannelNoise) -> impl Iterator<Item = f64> + '_ {
    let ChannelNoise { sigma, rho } = noise;
    let innovation = sigma * (1.0 - rho * rho).sqrt();
    (0..r.len()).map(move |k| {
        if k == 0 {
            r[0] / sigma
        } else {
            (r[k] - rho * r[k - 1]) / innovation
        }
    })
}

/// The noise of each channel of `residual`: its spread about its mean and its lag-one
/// correlation (clamped to [0, 0.99]).
pub fn measured_noise(residual: &Channels) -> Noise {
    residual
        .iter()
        .map(|r| {
            let n = r.len().max(2) as f64;
            let mean = r.iter().sum::<f64>() / n;
            let var = r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
            let lag = r
                .windows(2)
                .map(|w| (w[0] - mean) * (w[1] - mean))
                .sum::<f64>()
                / (n - 1.0);
            ChannelNoise {
                sigma: var.sqrt().max(1e-12),
                rho: if var > 0.0 {
                    (lag / var).clamp(0.0, 0.99)
                } else {
                    0.0
                },
            }
        })
        .collect()
}

/// The noise the sensor `spec` adds to a record at `rate_hz` read from a physics of
/// step `dt_s`: white noise held over each step through the RC pole (AR(1) with
/// ρ = e^{−dt/τ} per step, so e^{−every·dt/τ} per sample) plus the DAQ's quantisation.
pub fn predicted_noise(spec: &ImuSpec, rate_hz: f64, dt_s: f64) -> Noise {
    let every = (1.0 / (rate_hz * dt_s)).round().max(1.0);
    let lsb_v = 2.0 * spec.daq.range_v / (1u64 << spec.daq.bits) as f64;
    (0..6)
        .map(|c| {
            let triad = if c < 3 { &spec.accel } else { &spec.gyro };
            let tau = 1.0 / (2.0 * std::f64::consts::PI * triad.bandwidth_hz);
            let e = (-dt_s / tau).exp();
            let white = triad.noise_density * (0.5 / dt_s).sqrt();
            let filtered = white * white * (1.0 - e).powi(2) / (1.0 - e * e);
            let quantised = (lsb_v / triad.sensitivity_v).powi(2) / 12.0;
            let total = filtered + quantised;
            ChannelNoise {
                sigma: total.sqrt(),
                rho: e.powf(every) * filtered / total,
            }
        })
        .collect()
}

/// The Fisher information (in tolerance units) of the whitened record along the
/// parameter directions whose sensitivities are `d`.
pub(super) fn information(d: &[Channels], noise: &Noise) -> DMatrix<f64> {
    let white: Vec<Vec<f64>> = d.iter().map(|col| whitened(col, noise)).collect();
    let n = white.len();
    DMatrix::from_fn(n, n, |i, j| {
        white[i].iter().zip(&white[j]).map(|(a, b)| a * b).sum()
    })
}
