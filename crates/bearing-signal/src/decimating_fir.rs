//! Causal FIR filtering followed by decimation, computing only the kept outputs — the inner loop
//! of the fast kurtogram.
//!
//! `y[p] = Σ_{i=0}^{min(p, l−1)} h[i]·x[p − i]` for `p = phase, phase + step, …` (Matlab's
//! `filter(h, 1, x)(phase+1:step:end)`). Every output is summed tap by tap in the order
//! `i = 0, 1, …, l − 1`, exactly as the one-output-at-a-time loop does, so the results are the
//! same to the bit. The speed comes from two things: the input is first split into its `step`
//! polyphase components with real and imaginary parts apart ([`Polyphase`]), so that the samples
//! one tap needs for consecutive outputs are neighbours in memory; and [`LANES`] outputs are summed
//! side by side, which turns one long chain of dependent additions into `LANES` independent chains
//! that overlap in the pipeline and that the compiler puts into SIMD registers.
use realfft::num_complex::Complex64;

/// Outputs summed side by side.
const LANES: usize = 8;

/// Outputs computed per polyphase load in [`filter_decimate_chunked`]: the node signal is split
/// into its polyphase components one window of about `CHUNK_OUTPUTS · step` samples at a time
/// (a few hundred kB), never as a whole, so the filter needs no copy of the signal. (64 under
/// test, so that the property tests cross many window borders with short signals.)
const CHUNK_OUTPUTS: usize = if cfg!(test) { 64 } else { 1 << 13 };

/// A band signal as the chunked filter reads it.
#[derive(Clone, Copy)]
pub(crate) enum Signal<'a> {
    /// A real signal read as `x[i] − mean` (the centred record, without a centred copy).
    Centred(&'a [f64], f64),
    /// A complex band signal.
    Complex(&'a [Complex64]),
}

impl Signal<'_> {
    fn len(&self) -> usize {
        match self {
            Signal::Centred(x, _) => x.len(),
            Signal::Complex(x) => x.len(),
        }
    }

    /// Loads samples `lo..hi` into `poly` for decimation by `step`.
    fn load_window(&self, lo: usize, hi: usize, poly: &mut Polyphase, step: usize) {
        match *self {
            Signal::Centred(x, mean) => poly.load_centred(&x[lo..hi], mean, step),
            Signal::Complex(x) => poly.load_complex(&x[lo..hi], step),
        }
    }
}

/// `y[p] = Σ_{i=0}^{min(p, l−1)} h[i]·s[p − i]` for `p = phase, phase + step, … < len` into
/// `out` (cleared first, then reserved to the exact output count), [`CHUNK_OUTPUTS`] outputs per
/// load of a window of `s` into `poly`. Every window starts `l − 1` samples before its first
/// output (or at 0), so each output is the same tap-by-tap sum as in one load of the whole signal:
/// the same bits.
pub(crate) fn filter_decimate_chunked(
    poly: &mut Polyphase,
    s: Signal<'_>,
    step: usize,
    h: &[Complex64],
    phase: usize,
    out: &mut Vec<Complex64>,
) {
    out.clear();
    let n = s.len();
    if phase >= n || h.is_empty() {
        return;
    }
    let total = (n - phase).div_ceil(step);
    out.reserve_exact(total);
    let back = h.len() - 1;
    let mut k0 = 0;
    while k0 < total {
        let k1 = (k0 + CHUNK_OUTPUTS).min(total);
        let p0 = phase + k0 * step;
        let lo = p0.saturating_sub(back);
        let hi = phase + (k1 - 1) * step + 1;
        s.load_window(lo, hi, poly, step);
        poly.filter_decimate_append(h, p0 - lo, out);
        k0 = k1;
    }
}

/// A signal split into its `step` polyphase components, real and imaginary parts apart
/// (component `q` holds samples `q, q + step, q + 2·step, …`), so that the samples one tap
/// needs for consecutive decimated outputs lie next to each other in memory.
#[derive(Default)]
pub(crate) struct Polyphase {
    step: usize,
    len: usize,
    comp_len: usize,
    re: Vec<f64>,
    /// Empty for a real signal.
    im: Vec<f64>,
}

impl Polyphase {
    /// Loads a complex signal for decimation by `step` (≥ 1).
    pub(crate) fn load_complex(&mut self, x: &[Complex64], step: usize) {
        self.reset(x.len(), step, true);
        let c = self.comp_len;
        for q in 0..step.min(x.len()) {
            let (re, im) = (&mut self.re[q * c..], &mut self.im[q * c..]);
            for ((r, i), v) in re
                .iter_mut()
                .zip(im.iter_mut())
                .zip(x[q..].iter().step_by(step))
            {
                *r = v.re;
                *i = v.im;
            }
        }
    }

    /// Loads a real signal for decimation by `step` (≥ 1).
    #[cfg(test)]
    pub(crate) fn load_real(&mut self, x: &[f64], step: usize) {
        self.reset(x.len(), step, false);
        let c = self.comp_len;
        for q in 0..step.min(x.len()) {
            for (r, v) in self.re[q * c..].iter_mut().zip(x[q..].iter().step_by(step)) {
                *r = *v;
            }
        }
    }

    /// Loads the real signal `x[i] − mean` for decimation by `step` (≥ 1).
    pub(crate) fn load_centred(&mut self, x: &[f64], mean: f64, step: usize) {
        self.reset(x.len(), step, false);
        let c = self.comp_len;
        for q in 0..step.min(x.len()) {
            for (r, v) in self.re[q * c..].iter_mut().zip(x[q..].iter().step_by(step)) {
                *r = *v - mean;
            }
        }
    }

    /// Sizes the components for `len` samples decimated by `step`. The load that follows writes
    /// every sample's slot, so only the padding slots (component `q` past its
    /// `⌈(len − q)/step⌉` samples, at most one each) are zeroed here: zeroing the whole buffer
    /// for every chunk cost about a tenth of the fast kurtogram (callgrind, 48 kHz record).
    fn reset(&mut self, len: usize, step: usize, complex: bool) {
        self.step = step;
        self.len = len;
        let c = len.div_ceil(step);
        self.comp_len = c;
        self.re.resize(step * c, 0.0);
        if complex {
            self.im.resize(step * c, 0.0);
        } else {
            self.im.clear();
        }
        for q in 0..step {
            let samples = len.saturating_sub(q).div_ceil(step);
            self.re[q * c + samples..(q + 1) * c].fill(0.0);
            if complex {
                self.im[q * c + samples..(q + 1) * c].fill(0.0);
            }
        }
    }

    /// Position of sample `idx` in the component arrays.
    fn at(&self, idx: usize) -> usize {
        (idx % self.step) * self.comp_len + idx / self.step
    }

    /// `h[i]·x[p − i]` added to `acc` — the complex product, or for a real signal the product
    /// with a zero imaginary part without its terms that are exactly zero (same values; a zero
    /// result may differ in sign only).
    #[inline(always)]
    fn mul_add(&self, acc: &mut (f64, f64), h: Complex64, at: usize) {
        let xr = self.re[at];
        if self.im.is_empty() {
            acc.0 += h.re * xr;
            acc.1 += h.im * xr;
        } else {
            let xi = self.im[at];
            acc.0 += h.re * xr - h.im * xi;
            acc.1 += h.re * xi + h.im * xr;
        }
    }

    /// One output summed tap by tap (start-up and tail).
    fn output(&self, h: &[Complex64], p: usize) -> Complex64 {
        let mut acc = (0.0, 0.0);
        for (i, &hi) in h[..h.len().min(p + 1)].iter().enumerate() {
            self.mul_add(&mut acc, hi, self.at(p - i));
        }
        Complex64::new(acc.0, acc.1)
    }

    /// `LANES` consecutive outputs `p, p + step, …`, each summed tap by tap; every tap's samples
    /// are `LANES` neighbours in one component. Sample `p − i` of tap `i` lies at
    /// [`Self::at`]`(p − i)`, found by stepping back one sample per tap (component `q − 1`, or
    /// the last component one slot earlier) rather than by a division per tap, whose latency
    /// outweighed the tap's arithmetic.
    #[inline(always)]
    fn block<const COMPLEX: bool>(&self, h: &[Complex64], p: usize) -> [Complex64; LANES] {
        let (mut re, mut im) = ([0.0; LANES], [0.0; LANES]);
        let (step, c) = (self.step, self.comp_len);
        let (mut q, mut j) = (p % step, p / step);
        for hi in h {
            let start = q * c + j;
            if q == 0 {
                // After the last tap (sample 0) this wraps, unused.
                (q, j) = (step - 1, j.wrapping_sub(1));
            } else {
                q -= 1;
            }
            let xr: &[f64; LANES] = self.re[start..start + LANES].try_into().expect("lanes");
            if COMPLEX {
                let xi: &[f64; LANES] = self.im[start..start + LANES].try_into().expect("lanes");
                for k in 0..LANES {
                    re[k] += hi.re * xr[k] - hi.im * xi[k];
                    im[k] += hi.re * xi[k] + hi.im * xr[k];
                }
            } else {
                for k in 0..LANES {
                    re[k] += hi.re * xr[k];
                    im[k] += hi.im * xr[k];
                }
            }
        }
        std::array::from_fn(|k| Complex64::new(re[k], im[k]))
    }

    /// `y[p] = Σ_{i=0}^{min(p, l−1)} h[i]·x[p − i]` for `p = phase, phase + step, … < len`
    /// (see the module docs) into `out`, which is cleared first.
    #[cfg(test)]
    pub(crate) fn filter_decimate(&self, h: &[Complex64], phase: usize, out: &mut Vec<Complex64>) {
        out.clear();
        self.filter_decimate_append(h, phase, out);
    }

    /// [`Self::filter_decimate`] appending to `out`.
    ///
    /// On x86-64 CPUs with AVX the same code is compiled a second time for AVX (4 lanes per
    /// register instead of SSE2's 2) and chosen at run time. Without FMA the products and sums
    /// are the same IEEE operations in the same order, so both give the same bits.
    pub(crate) fn filter_decimate_append(
        &self,
        h: &[Complex64],
        phase: usize,
        out: &mut Vec<Complex64>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the running CPU supports AVX, checked on the line above.
            #[allow(unsafe_code)]
            unsafe {
                self.filter_decimate_avx(h, phase, out)
            };
            return;
        }
        self.filter_decimate_portable(h, phase, out);
    }

    /// [`Self::filter_decimate_portable`] compiled with AVX enabled.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[allow(unsafe_code)]
    unsafe fn filter_decimate_avx(&self, h: &[Complex64], phase: usize, out: &mut Vec<Complex64>) {
        self.filter_decimate_portable(h, phase, out);
    }

    /// The outputs appended to `out`.
    #[inline(always)]
    fn filter_decimate_portable(&self, h: &[Complex64], phase: usize, out: &mut Vec<Complex64>) {
        let (n, step, l) = (self.len, self.step, h.len());
        let mut p = phase;
        // Start-up: fewer samples than taps.
        while p < n && p + 1 < l {
            out.push(self.output(h, p));
            p += step;
        }
        // Steady state, LANES outputs at a time.
        while p + (LANES - 1) * step < n {
            let block = if self.im.is_empty() {
                self.block::<false>(h, p)
            } else {
                self.block::<true>(h, p)
            };
            out.extend_from_slice(&block);
            p += LANES * step;
        }
        // The last outputs, one at a time.
        while p < n {
            out.push(self.output(h, p));
            p += step;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The plain one-output-at-a-time loop (the fast kurtogram's original form).
    fn reference(x: &[Complex64], h: &[Complex64], step: usize, phase: usize) -> Vec<Complex64> {
        let mut out = Vec::new();
        let mut p = phase;
        while p < x.len() {
            let mut acc = Complex64::new(0.0, 0.0);
            for i in 0..h.len().min(p + 1) {
                let (hi, xi) = (h[i], x[p - i]);
                acc = Complex64::new(
                    acc.re + (hi.re * xi.re - hi.im * xi.im),
                    acc.im + (hi.re * xi.im + hi.im * xi.re),
                );
            }
            out.push(acc);
            p += step;
        }
        out
    }

    fn bits(v: &[Complex64]) -> Vec<(u64, u64)> {
        v.iter().map(|c| (c.re.to_bits(), c.im.to_bits())).collect()
    }

    fn complex_vec(max_len: usize) -> impl Strategy<Value = Vec<Complex64>> {
        prop::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 0..max_len)
            .prop_map(|v| v.into_iter().map(|(a, b)| Complex64::new(a, b)).collect())
    }

    proptest! {
        #[test]
        fn complex_form_equals_the_reference_to_the_bit(
            x in complex_vec(300),
            h in complex_vec(30).prop_filter("taps", |h| !h.is_empty()),
            step in 1usize..5,
            phase in 0usize..4,
        ) {
            let (mut poly, mut out) = (Polyphase::default(), Vec::new());
            // A reused buffer: NaN left in every slot by a longer signal, another step, must not
            // reach the outputs (a load writes every sample's slot, reset zeroes the padding).
            poly.load_complex(&vec![Complex64::new(f64::NAN, f64::NAN); 333], step + 1);
            poly.load_complex(&x, step);
            poly.filter_decimate(&h, phase, &mut out);
            prop_assert_eq!(bits(&out), bits(&reference(&x, &h, step, phase)));
            out.clear();
            poly.filter_decimate_portable(&h, phase, &mut out);
            prop_assert_eq!(bits(&out), bits(&reference(&x, &h, step, phase)));
        }

        #[test]
        fn chunked_form_equals_the_reference_to_the_bit(
            x in complex_vec(5 * CHUNK_OUTPUTS + 20),
            h in complex_vec(30).prop_filter("taps", |h| !h.is_empty()),
            step in 1usize..4,
            phase in 0usize..4,
        ) {
            // Several windows: outputs across window borders are the full sums.
            let (mut poly, mut out) = (Polyphase::default(), Vec::new());
            filter_decimate_chunked(&mut poly, Signal::Complex(&x), step, &h, phase, &mut out);
            prop_assert_eq!(bits(&out), bits(&reference(&x, &h, step, phase)));
            prop_assert_eq!(out.capacity(), out.len());
        }

        #[test]
        fn centred_chunked_form_equals_the_centred_copy(
            x in prop::collection::vec(-1e3f64..1e3, 0..5 * CHUNK_OUTPUTS + 20),
            mean in -10.0f64..10.0,
            h in complex_vec(30).prop_filter("taps", |h| !h.is_empty()),
            step in 1usize..4,
            phase in 0usize..4,
        ) {
            // The mean subtracted while loading = the filter of a centred copy, loaded at once.
            let xc: Vec<f64> = x.iter().map(|v| v - mean).collect();
            let (mut poly, mut whole) = (Polyphase::default(), Vec::new());
            poly.load_real(&vec![f64::NAN; 777], step + 2);
            poly.load_real(&xc, step);
            poly.filter_decimate(&h, phase, &mut whole);
            let mut out = Vec::new();
            filter_decimate_chunked(&mut poly, Signal::Centred(&x, mean), step, &h, phase, &mut out);
            prop_assert_eq!(bits(&out), bits(&whole));
        }

        #[test]
        fn real_form_equals_the_complex_reference(
            x in prop::collection::vec(-1e3f64..1e3, 0..300)
                .prop_filter("no zero samples", |x| x.iter().all(|v| *v != 0.0)),
            h in complex_vec(30).prop_filter("nonzero taps", |h| {
                !h.is_empty() && h.iter().all(|c| c.re != 0.0 && c.im != 0.0)
            }),
            step in 1usize..5,
            phase in 0usize..4,
        ) {
            let z: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            let (mut poly, mut out) = (Polyphase::default(), Vec::new());
            poly.load_real(&x, step);
            poly.filter_decimate(&h, phase, &mut out);
            prop_assert_eq!(bits(&out), bits(&reference(&z, &h, step, phase)));
        }
    }
}
