//! Spectral windows (periodic, "DFT-even" cosine sums) and their figures of merit.
//!
//! Every window is a cosine sum `w[n] = Σ_m (−1)^m a_m cos(2π m n / N)`, n = 0..N−1 (Harris 1978,
//! "On the use of windows for harmonic analysis with the DFT", Proc. IEEE 66(1)). Periodic windows
//! make the coherent gain `a_0` and the equivalent noise bandwidth
//! `ENBW = N Σw² / (Σw)² = (a_0² + ½ Σ_{m≥1} a_m²) / a_0²` (bins) exact for N > 2·(number of terms).
//!
//! | window | ENBW (bins) | worst scalloping (amplitude) | main-lobe half width (bins) |
//! |---|---|---|---|
//! | Rectangular | 1.0 | −36.3 % (−3.92 dB) | 1 |
//! | Hann | 1.5 | −15.1 % (−1.42 dB) | 2 |
//! | FlatTop (Matlab `flattopwin` coefficients) | 3.77 | < 0.02 % | 5 |
//! | BlackmanHarris (4-term, −92 dB side lobes) | 2.00 | −9.2 % (−0.83 dB) | 4 |

use realfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A spectral window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum Window {
    /// No window (all ones): best resolution, worst leakage and scalloping.
    Rectangular,
    /// Hann (raised cosine), `a = [0.5, 0.5]`.
    #[default]
    Hann,
    /// Flat-top window with the five coefficients of Matlab's `flattopwin` (D'Antona & Ferrero 2006):
    /// amplitude-accurate anywhere between bins, wide main lobe.
    FlatTop,
    /// Minimum 4-term Blackman–Harris window (Harris 1978, Table I: highest side lobe −92 dB):
    /// narrow enough for lines a few bins apart, and leakage from lines beyond its 4-bin main
    /// lobe below 3e-5 of their amplitude (the weights of [`crate::Estimator::WeightedLeastSquares`]).
    BlackmanHarris,
}

const RECT: [f64; 1] = [1.0];
const HANN: [f64; 2] = [0.5, 0.5];
const BLACKMAN_HARRIS: [f64; 4] = [0.358_75, 0.488_29, 0.141_28, 0.011_68];
const FLATTOP: [f64; 5] = [
    0.215_578_95,
    0.416_631_58,
    0.277_263_158,
    0.083_578_947,
    0.006_947_368,
];

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        1.0
    } else {
        (PI * x).sin() / (PI * x)
    }
}

impl Window {
    /// The cosine-sum coefficients `a_m` (`w[n] = Σ_m (−1)^m a_m cos(2π m n / N)`).
    pub fn cosine_coefficients(self) -> &'static [f64] {
        match self {
            Window::Rectangular => &RECT,
            Window::Hann => &HANN,
            Window::FlatTop => &FLATTOP,
            Window::BlackmanHarris => &BLACKMAN_HARRIS,
        }
    }

    /// Value of the periodic window of length `n` at sample `i` (0-based).
    pub fn value(self, i: usize, n: usize) -> f64 {
        let x = 2.0 * PI * i as f64 / n.max(1) as f64;
        let a = self.cosine_coefficients();
        // The m = 0 term is a_0 exactly (cos 0 = 1), so it is not computed.
        a.iter().enumerate().skip(1).fold(a[0], |s, (m, am)| {
            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
            s + sign * am * (m as f64 * x).cos()
        })
    }

    /// The periodic window of length `n`.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        (0..n).map(|i| self.value(i, n)).collect()
    }

    /// Coherent gain `Σw / N` in the limit of long windows (= a_0): a sine of amplitude A reads
    /// `A · N · a_0 / 2` in its DFT bin.
    pub fn coherent_gain(self) -> f64 {
        self.cosine_coefficients()[0]
    }

    /// Equivalent noise bandwidth in bins, `N Σw²/(Σw)²` (exact for periodic windows).
    pub fn enbw_bins(self) -> f64 {
        let a = self.cosine_coefficients();
        let rest: f64 = a[1..].iter().map(|v| 0.5 * v * v).sum();
        (a[0] * a[0] + rest) / (a[0] * a[0])
    }

    /// Half width of the main lobe in bins (distance from the peak to the first zero).
    pub fn main_lobe_half_width_bins(self) -> f64 {
        (self.cosine_coefficients().len()) as f64
    }

    /// Normalised magnitude of the window's transform `|W(ν)| / W(0)` at an offset of `nu_bins`
    /// bins, in the limit of long windows:
    /// `W(ν)/W(0) = [a_0 sinc ν + Σ_{m≥1} (a_m/2)(sinc(ν−m) + sinc(ν+m))] / a_0`.
    pub fn kernel(self, nu_bins: f64) -> f64 {
        let a = self.cosine_coefficients();
        let mut s = a[0] * sinc(nu_bins);
        for (m, am) in a.iter().enumerate().skip(1) {
            let mf = m as f64;
            s += 0.5 * am * (sinc(nu_bins - mf) + sinc(nu_bins + mf));
        }
        (s / a[0]).abs()
    }

    /// Exact normalised magnitude `|W(ν)| / W(0)` of the periodic window of length `n` at an
    /// offset of `nu_bins` bins (finite-N Dirichlet kernels).
    pub fn kernel_exact(self, nu_bins: f64, n: usize) -> f64 {
        let nf = n as f64;
        // K(u) = Σ_{k<N} e^{-j2πuk/N} = e^{-jπu(N-1)/N} sin(πu) / sin(πu/N).
        let dirichlet = |u: f64| -> Complex64 {
            let den = (PI * u / nf).sin();
            let mag = if den.abs() < 1e-14 {
                // u is a multiple of N: limit value ±N.
                let k = (u / nf).round();
                nf * if (k * (nf - 1.0)) as i64 % 2 == 0 {
                    1.0
                } else {
                    -1.0
                }
            } else {
                (PI * u).sin() / den
            };
            Complex64::from_polar(1.0, -PI * u * (nf - 1.0) / nf) * mag
        };
        let a = self.cosine_coefficients();
        let mut s = Complex64::new(0.0, 0.0);
        for (m, am) in a.iter().enumerate() {
            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
            let mf = m as f64;
            if m == 0 {
                s += dirichlet(nu_bins) * *am;
            } else {
                s += (dirichlet(nu_bins - mf) + dirichlet(nu_bins + mf)) * (0.5 * sign * am);
            }
        }
        s.norm() / (a[0] * nf)
    }

    /// Worst-case scalloping loss as a fraction of the amplitude: a sine half-way between two bins
    /// reads `(1 − loss)·A` at the larger bin (long-window limit).
    pub fn worst_case_scalloping(self) -> f64 {
        1.0 - self.kernel(0.5)
    }

    /// Default factor `k` of the resolution guard of the peak-search estimator: two lines count as
    /// resolved when they are more than `k · ENBW` bins apart.
    ///
    /// Chosen so that the neighbour's main lobe does not reach the two bins the interpolation reads
    /// and its side-lobe leakage there stays below ~0.5 % per unit amplitude ratio:
    /// Rectangular k = 4 (4 bins; Dirichlet leakage at 3 bins ≈ 1/(3π) ≈ 10 %, so rectangular peak
    /// reading is only approximate), Hann k = 3 (4.5 bins; leakage at 3.5 bins
    /// ≈ 1/(π·3.5·(3.5²−1)) ≈ 0.8 %, at 4.5 bins 0.4 %), FlatTop k = 2 (7.5 bins, outside the 5-bin
    /// main lobe plus the interpolation bin; flat-top side lobes are below −90 dB),
    /// BlackmanHarris k = 2.5 (5 bins: the 4-bin main lobe plus the interpolation bin; side lobes
    /// below −92 dB).
    pub fn default_resolution_factor(self) -> f64 {
        match self {
            Window::Rectangular => 4.0,
            Window::Hann => 3.0,
            Window::FlatTop => 2.0,
            Window::BlackmanHarris => 2.5,
        }
    }
}
