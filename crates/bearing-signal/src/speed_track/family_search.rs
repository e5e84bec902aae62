//! The family search of [`SpectrumAnalyzer::track_speed_with_envelope`] (its module docs,
//! steps 2–3): the cell of largest statistic S over the **fine grid** of every family, and the
//! grid's size M for the union bound.
//!
//! **The fine grid and its statistic.** For family O, slopes c₁ = i·s (s = 1/(O T), widened so
//! that at most [`MAX_CHIRP_SLOPES`] are scanned) and mean speeds c₀ on the bins of one
//! zero-padded FFT of the envelope dechirped at harmonic h's rate h·O·c₁; S sums over h the
//! power at bin h·k over its local median floor ([`normalise_by_local_median`]). Scanning every
//! slope costs one FFT of the padded record per slope, harmonic and family: the work grows as
//! the square of the duration (2.9 s for 10 s at 48 kHz over 600–2400 rpm).
//!
//! **Exhaustive or coarse-to-fine.** Where that work is at most [`EXHAUSTIVE_WORK`] every
//! slope is scanned. Above it, a **semi-coherent** stage finds each family's best neighbourhood
//! (the method of hierarchical searches for long weak chirps, e.g. Brady & Creighton, Phys. Rev.
//! D 61 (2000) 082001): the envelope is cut into K segments, each dechirped on one shared grid of
//! rates and transformed (a short FFT), and for every (c₀, c₁) of a grid matched to the
//! segments' resolution the normalised powers at h·O·(c₀ + c₁ u_k) are summed over segments k
//! and harmonics h (a Hough sum: the incoherent sum loses about √K in sensitivity, not the
//! coherent gain of each segment). Then the segments' complex spectra, **stitched** coherently
//! with the model's phase at each segment's centre, give the whole record's coherent statistic
//! at any fine cell for O(K·H) work and no FFT ([`Coarse::stitched_row`]); it is evaluated on the
//! fine grid within [`WINDOW`] coarse steps of each family's [`CANDIDATES`] best Hough cells, and
//! the best fine slope is scanned exactly, as above. On the bench's 10 s at 48 kHz over
//! 600–2400 rpm (K = 32) the search takes 28 ms.
//!
//! **Why the stated bound stays true.** Whatever cell the search ends on, its statistic is at
//! most the largest over the whole fine grid, so P(S > s) ≤ M · Q_H(s) with M the fine grid's
//! size, however the cell was chosen. The coarse stage can only miss a weak train (where the
//! exhaustive scan would have found it), never state a probability smaller than the truth; and
//! where the exhaustive scan's best cell lies in the scanned neighbourhood, the result is the
//! exhaustive scan's, bit for bit (same cells, same order, same arithmetic).

use super::{dechirp_into, TrackOptions, MAX_CHIRP_SLOPES};
use realfft::num_complex::Complex64;
use std::sync::Arc;

/// Bins per block of the fine statistic's local noise floor: 256 bins of the unpadded record
/// (the padding is 4×), narrow enough to follow the envelope spectrum's slope over a band of a
/// few hundred lines, wide enough that a line (a few bins) leaves the median alone.
pub(super) const NOISE_BLOCK: usize = 1024;

/// Bins per block of the coarse stage's floor (32 independent bins of a segment): it only ranks
/// the cells of one family.
const COARSE_BLOCK: usize = 128;

/// Largest work (FFT operations, len · log₂ len per transform) of an exhaustive scan: about
/// 0.15 s on one core of the machine that measured `cargo bench -p bearing-benches --bench
/// orders`. A 2 s record at 12 kHz over 0.4–1.2 × 1800 rpm is 3 · 10⁸.
const EXHAUSTIVE_WORK: f64 = 1e9;

/// Largest work of the coarse stage's Hough sum (additions); the number of segments is the
/// smallest power of two that keeps it below (some 12 ms). Fewer segments cost more here and
/// far more in the stitched sum (its cells around a candidate grow as K², each costs K), and
/// lose less sensitivity.
const COARSE_WORK: f64 = 1e8;

/// Fewest samples per segment of the coarse stage.
const MIN_SEGMENT: usize = 32;

/// The floor's allowance for its own estimation error: the median of n exponentials has a
/// relative standard deviation of 1 / (ln 2 · √n) (asymptotically; n = `independent` bins), and
/// the floor is raised by two of them (so that a floor estimated too low, which would inflate
/// every statistic of its block, is covered in 97.7 % of the blocks).
pub(super) fn floor_allowance(independent: usize) -> f64 {
    1.0 + 2.0 / (std::f64::consts::LN_2 * (independent.max(1) as f64).sqrt())
}

/// The median of `v` (reordered).
pub(super) fn median(v: &mut [f64]) -> f64 {
    let m = v.len() / 2;
    *v.select_nth_unstable_by(m, f64::total_cmp).1
}

/// Calls `f(range, floor)` for each block of `block` bins of `p`: its floor is the median of
/// the block over ln 2 (the median of an exponential), times [`floor_allowance`] of its
/// independent bins (a quarter of them: the FFTs are padded at least fourfold; a last block
/// shorter than half a block is judged with the one before). `tmp` is the work space of the
/// medians (kept by the caller: this runs once per FFT of the search).
fn for_each_block_floor(
    p: &[f64],
    block: usize,
    tmp: &mut Vec<f64>,
    mut f: impl FnMut(std::ops::Range<usize>, f64),
) {
    let mut floor = 0.0;
    for (b, chunk) in p.chunks(block).enumerate() {
        if chunk.len() >= block / 2 || b == 0 {
            tmp.clear();
            tmp.extend_from_slice(chunk);
            floor = median(tmp) / std::f64::consts::LN_2 * floor_allowance(chunk.len() / 4);
        }
        f(b * block..b * block + chunk.len(), floor);
    }
}

/// `p` divided by its local noise floor ([`for_each_block_floor`]); bins of a zero floor give 0.
fn normalise_by_local_median(p: &[f64], block: usize, out: &mut Vec<f64>, tmp: &mut Vec<f64>) {
    out.clear();
    out.resize(p.len(), 0.0);
    for_each_block_floor(p, block, tmp, |r, floor| {
        for (d, &v) in out[r.clone()].iter_mut().zip(&p[r]) {
            *d = if floor > 0.0 { v / floor } else { 0.0 };
        }
    });
}

/// The best cell of the family search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Best {
    /// Its statistic S.
    pub statistic: f64,
    /// Index of its family.
    pub family: usize,
    /// Its mean speed c₀ and slope c₁, Hz.
    pub c: [f64; 2],
    /// Cells of the fine grid, every family's (M of the union bound).
    pub cells: f64,
    /// Segments of the coarse stage (0: every slope was scanned).
    pub segments: usize,
}

impl Best {
    /// No cell yet, over a fine grid of `cells` cells.
    fn none(cells: f64) -> Self {
        Self {
            statistic: f64::NEG_INFINITY,
            family: 0,
            c: [0.0; 2],
            cells,
            segments: 0,
        }
    }
}

/// The exhaustive scan: every slope of every family's fine grid, into `best`.
fn scan_every_slope(g: &Grid<'_>, fine: &mut Fine, best: &mut Best) {
    for (fam, &order) in g.orders.iter().enumerate() {
        let n = g.slopes(order);
        fine.scan(g, fam, -n..=n, best);
    }
}

/// The search's geometry: the decimated envelope and the range of its speeds.
struct Grid<'a> {
    y: &'a [f64],
    fs: f64,
    duration: f64,
    lo: f64,
    hi: f64,
    reach: f64,
    orders: &'a [f64],
    hs: usize,
    /// Length of the fine FFTs.
    len: usize,
}

impl<'a> Grid<'a> {
    fn new(y: &'a [f64], fs: f64, o: &TrackOptions, orders: &'a [f64], harmonics: u32) -> Self {
        let duration = y.len() as f64 / fs;
        let (lo, hi) = (o.min_rpm / 60.0, o.max_rpm / 60.0);
        Self {
            y,
            fs,
            duration,
            lo,
            hi,
            reach: (0.5 * (hi - lo)).min(0.5 * o.max_change_per_s * duration * hi),
            orders,
            hs: harmonics as usize,
            len: (4 * y.len()).next_power_of_two(),
        }
    }

    /// The fine slope step of family `order`, Hz.
    fn step(&self, order: f64) -> f64 {
        (1.0 / (order * self.duration)).max(2.0 * self.reach / MAX_CHIRP_SLOPES as f64)
    }

    /// Slopes on either side of 0 of family `order`.
    fn slopes(&self, order: f64) -> i64 {
        (self.reach / self.step(order)).floor() as i64
    }

    /// The fine bins k0..=k1 of mean speeds whose ends stay in range at slope `c1` (`None`:
    /// none).
    fn bins(&self, order: f64, c1: f64) -> Option<(usize, usize)> {
        let bin = self.fs / self.len as f64;
        let k0 = (order * (self.lo + c1.abs()) / bin).ceil() as usize;
        let k1 =
            ((order * (self.hi - c1.abs()) / bin).floor() as usize).min(self.len / 2 / self.hs);
        (k1 >= k0.max(1)).then_some((k0, k1))
    }

    /// Cells of the fine grid, every family's.
    fn cells(&self) -> f64 {
        self.orders
            .iter()
            .map(|&order| {
                let n = self.slopes(order);
                (-n..=n)
                    .filter_map(|i| self.bins(order, i as f64 * self.step(order)))
                    .map(|(k0, k1)| (k1 - k0 + 1) as f64)
                    .sum::<f64>()
            })
            .sum()
    }

    /// The work of the exhaustive scan (one FFT of `len` per slope, harmonic and family).
    fn exhaustive_work(&self) -> f64 {
        let slopes: f64 = self
            .orders
            .iter()
            .map(|&order| 2.0 * self.slopes(order) as f64 + 1.0)
            .sum();
        let len = self.len as f64;
        slopes * self.hs as f64 * len * len.log2()
    }
}

/// The fine scan's FFT and work space.
struct Fine {
    fft: Arc<dyn rustfft::Fft<f64>>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
    power: Vec<f64>,
    seg: Vec<f64>,
    block: Vec<f64>,
    acc: Vec<f64>,
}

impl Fine {
    fn new(len: usize) -> Self {
        let fft = crate::plan_cache::complex_forward(&mut rustfft::FftPlanner::new(), len);
        let scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        Self {
            fft,
            buf: vec![Complex64::new(0.0, 0.0); len],
            scratch,
            power: Vec::new(),
            seg: Vec::new(),
            block: Vec::with_capacity(NOISE_BLOCK),
            acc: Vec::new(),
        }
    }

    /// Scans the fine slopes `slopes` of family `fam`, keeping in `best` the cell of largest
    /// statistic (the first of equals, in the order of families, slopes and bins).
    fn scan(
        &mut self,
        g: &Grid<'_>,
        fam: usize,
        slopes: impl Iterator<Item = i64>,
        best: &mut Best,
    ) {
        let order = g.orders[fam];
        let bin = g.fs / g.len as f64;
        for i in slopes {
            let c1 = i as f64 * g.step(order);
            let Some((k0, k1)) = g.bins(order, c1) else {
                continue;
            };
            self.acc.clear();
            self.acc.resize(k1 - k0 + 1, 0.0);
            for h in 1..=g.hs {
                dechirp_into(g.y, g.fs, h as f64 * order * c1, g.duration, &mut self.buf);
                self.fft
                    .process_with_scratch(&mut self.buf, &mut self.scratch);
                self.power.clear();
                let powers = self.buf[h * k0..=h * k1].iter().map(|z| z.norm_sqr());
                self.power.extend(powers);
                normalise_by_local_median(&self.power, NOISE_BLOCK, &mut self.seg, &mut self.block);
                for (a, k) in self.acc.iter_mut().zip(0..) {
                    *a += self.seg[h * k];
                }
            }
            for (a, k) in self.acc.iter().zip(k0..) {
                if *a > best.statistic {
                    best.statistic = *a;
                    best.family = fam;
                    best.c = [k as f64 * bin / order, c1];
                }
            }
        }
    }
}

/// The family search (module docs): the best cell over every family's fine grid. `None` when
/// the record or the range leaves nothing to scan.
pub(super) fn family_search(
    y: &[f64],
    fs: f64,
    o: &TrackOptions,
    orders: &[f64],
    harmonics: u32,
) -> Option<Best> {
    let g = Grid::new(y, fs, o, orders, harmonics);
    if y.len() < 16 || g.len > 1 << 24 {
        return None;
    }
    let mut best = Best::none(g.cells());
    let mut fine = Fine::new(g.len);
    if g.exhaustive_work() <= EXHAUSTIVE_WORK {
        scan_every_slope(&g, &mut fine, &mut best);
    } else {
        let coarse = Coarse::new(&g);
        best.segments = coarse.k;
        for fam in 0..orders.len() {
            // The stitched sum's best slope alone: the stitched sum is the whole record's
            // coherent sum up to the segments' rounding of bin and rate, which varies slowly
            // with the slope, so its best slope is the exact scan's (the test checks it, bit for
            // bit, wherever the search could set the speed); each slope scanned costs H FFTs of
            // the padded record.
            if let Some(i) = coarse.best_fine_cell(&g, fam) {
                fine.scan(&g, fam, i..=i, &mut best);
            }
        }
    }
    best.statistic.is_finite().then_some(best)
}

/// Candidates of each family the Hough sum hands to the stitched coherent sum: the rows (slopes)
/// of largest Hough sum.
const CANDIDATES: usize = 4;

/// Half-width of the stitched sum's window around a candidate, in coarse steps (of slope and
/// of mean speed): a weak train's Hough peak is broad and its noise moves it.
const WINDOW: f64 = 2.0;

/// The coarse stage (module docs): every segment's spectrum at every rate of the shared grid,
/// each bin divided by the square root of its local floor (|z|² is exponential of mean at most
/// 1 in noise).
struct Coarse {
    /// Segments.
    k: usize,
    /// Samples per segment.
    l: usize,
    /// Bin width of a segment's padded FFT, Hz.
    b: f64,
    /// Rate step of the shared grid (Hz at the record's ends, as h·O·c₁).
    da: f64,
    /// Rates on either side of 0.
    rates: i64,
    /// Bins kept per spectrum.
    nb: usize,
    /// Normalised spectra, `[(rate + rates) · k + segment] · nb + bin`.
    z: Vec<Complex64>,
    /// Their powers |z|², same layout.
    pw: Vec<f64>,
}

impl Coarse {
    /// The smallest power of two of segments whose Hough sum stays within [`COARSE_WORK`] and
    /// whose spectra within four times the fine FFT's length (segments of at least
    /// [`MIN_SEGMENT`] samples), and its spectra.
    fn new(g: &Grid<'_>) -> Self {
        let mut geo = Segments::new(g, 4);
        while g.y.len() / (2 * geo.k) >= MIN_SEGMENT
            && (geo.hough_work(g) > COARSE_WORK || geo.size() > 4 * g.len)
        {
            geo = Segments::new(g, 2 * geo.k);
        }
        Self::spectra(g, geo)
    }

    fn spectra(g: &Grid<'_>, geo: Segments) -> Self {
        let Segments {
            k,
            l,
            ls,
            b,
            da,
            rates,
            nb,
        } = geo;
        let t_seg = l as f64 / g.fs;
        let fft = crate::plan_cache::complex_forward(&mut rustfft::FftPlanner::new(), ls);
        let mut buf = vec![Complex64::new(0.0, 0.0); ls];
        let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        let (mut power, mut tmp, mut centred) = (Vec::new(), Vec::new(), Vec::with_capacity(l));
        let mut z = Vec::with_capacity(geo.size());
        for r in -rates..=rates {
            // The segment's own chirp a (t²/T_seg − t) with a = r·da·T_seg/T: r·da τ²/T about
            // its centre, up to a constant phase (`Coarse::stitched_row` removes it).
            let a = r as f64 * da * t_seg / g.duration;
            for seg in g.y.chunks_exact(l).take(k) {
                // Each segment's own mean removed: its leakage would raise the floor of the
                // lowest bins (a segment's sidelobes are K times wider than the record's).
                let mean = seg.iter().sum::<f64>() / l as f64;
                centred.clear();
                centred.extend(seg.iter().map(|v| v - mean));
                dechirp_into(&centred, g.fs, a, t_seg, &mut buf);
                fft.process_with_scratch(&mut buf, &mut scratch);
                power.clear();
                power.extend(buf[..nb].iter().map(|v| v.norm_sqr()));
                let start = z.len();
                z.extend_from_slice(&buf[..nb]);
                for_each_block_floor(&power, COARSE_BLOCK, &mut tmp, |range, floor| {
                    let w = if floor > 0.0 {
                        floor.sqrt().recip()
                    } else {
                        0.0
                    };
                    z[start + range.start..start + range.end]
                        .iter_mut()
                        .for_each(|v| *v *= w);
                });
            }
        }
        let pw = z.iter().map(|v| v.norm_sqr()).collect();
        Self {
            k,
            l,
            b,
            da,
            rates,
            nb,
            z,
            pw,
        }
    }

    /// The coarse slope step of family `order`: the top harmonic's line moves by at most one
    /// segment bin at the record's ends between neighbours (the mean speed's step is half).
    fn slope_step(&self, g: &Grid<'_>, order: f64) -> f64 {
        2.0 * self.b / (g.hs as f64 * order)
    }

    /// Segment `s`'s centre in u = 2t/T − 1.
    fn centre_u(&self, g: &Grid<'_>, s: usize) -> f64 {
        2.0 * ((s as f64 + 0.5) * self.l as f64 / g.fs) / g.duration - 1.0
    }

    /// Where the row of rate `r`, segment `s` starts.
    fn row_start(&self, r: i64, s: usize) -> usize {
        ((r + self.rates) as usize * self.k + s) * self.nb
    }

    /// The nearest rate of the shared grid to `a` (as h·O·c₁).
    fn rate(&self, a: f64) -> i64 {
        ((a / self.da).round() as i64).clamp(-self.rates, self.rates)
    }

    /// (Hough sum, c₀, c₁) of family `fam`'s [`CANDIDATES`] slopes of largest Hough sum, each
    /// at its best mean speed, largest first.
    fn candidates(&self, g: &Grid<'_>, fam: usize) -> Vec<(f64, f64, f64)> {
        let order = g.orders[fam];
        let d1 = self.slope_step(g, order);
        let d0 = 0.5 * d1;
        let m1 = (g.reach / d1).floor() as i64;
        let u: Vec<f64> = (0..self.k).map(|s| self.centre_u(g, s)).collect();
        // c₀ = (p0 + j) d0 puts the top harmonic's line j bins on, harmonic h's h/H bins.
        let longest = ((g.hi - g.lo) / d0).floor() as usize + 2;
        let tables: Vec<Vec<u32>> = (1..=g.hs)
            .map(|h| {
                if h < g.hs {
                    strides(h, g.hs, longest)
                } else {
                    Vec::new()
                }
            })
            .collect();
        let mut acc = Vec::new();
        let mut rows: Vec<(f64, f64, f64)> = Vec::new();
        for m in -m1..=m1 {
            let c1 = m as f64 * d1;
            let p0 = ((g.lo + c1.abs()) / d0).ceil() as i64;
            let p1 = ((g.hi - c1.abs()) / d0).floor() as i64;
            if p1 < p0 {
                continue;
            }
            acc.clear();
            acc.resize((p1 - p0 + 1) as usize, 0.0);
            for h in 1..=g.hs {
                let ho = h as f64 * order;
                let r = self.rate(ho * c1);
                for (s, &us) in u.iter().enumerate() {
                    let start = self.row_start(r, s);
                    let row = &self.pw[start..start + self.nb];
                    let off = (ho * (p0 as f64 * d0 + c1 * us)) / self.b + 0.5;
                    add_row(&mut acc, row, off, g.hs, &tables[h - 1]);
                }
            }
            let (j, &v) = acc
                .iter()
                .enumerate()
                .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(&x.0)))
                .expect("a row of at least one cell");
            rows.push((v, (p0 + j as i64) as f64 * d0, c1));
        }
        rows.sort_by(|x, y| y.0.total_cmp(&x.0));
        rows.truncate(CANDIDATES);
        rows
    }

    /// The stitched coherent statistic of family `order` at slope `c1` and the mean speeds
    /// c₀ = k·bin/O of the fine bins k in `ks` (bin = f_s / the fine FFT's length), into `out` (one per bin): for each harmonic h,
    /// |Σ_k e^{−j2π φ_k} z_k|² / K, z_k segment k's normalised bin nearest the line's frequency
    /// f_k = h·O·(c₀ + c₁ u_k) at its centre (dechirped at the nearest rate), φ_k the line's
    /// phase h·O·θ(t_k) at the centre plus the segment's own phase references (its chirp's
    /// constant, the bin's phase at the centre). Exponential of mean at most 1 per harmonic in
    /// noise; the whole record's coherent power where the train is (up to the rounding of bin
    /// and rate). Along the row the phase advances by a phasor product per bin.
    fn stitched_row(
        &self,
        g: &Grid<'_>,
        order: f64,
        c1: f64,
        ks: (usize, usize),
        out: &mut Vec<f64>,
        sums: &mut Vec<Complex64>,
    ) {
        let cis = |turns: f64| {
            let (sn, cs) = (-std::f64::consts::TAU * (turns - turns.floor())).sin_cos();
            Complex64::new(cs, sn)
        };
        let t_seg = self.l as f64 / g.fs;
        let bin = g.fs / g.len as f64;
        let n = ks.1 + 1 - ks.0;
        out.clear();
        out.resize(n, 0.0);
        let c0_step = bin / order;
        let c0 = ks.0 as f64 * c0_step;
        for h in 1..=g.hs {
            let ho = h as f64 * order;
            let r = self.rate(ho * c1);
            // The chirp's constant a_r T_seg² / (4 T), in turns.
            let chirp_const = r as f64 * self.da * t_seg * t_seg / (4.0 * g.duration);
            sums.clear();
            sums.resize(n, Complex64::new(0.0, 0.0));
            for s in 0..self.k {
                let t_c = (s * self.l) as f64 / g.fs + 0.5 * t_seg;
                let u = 2.0 * t_c / g.duration - 1.0;
                let start = self.row_start(r, s);
                let row = &self.z[start..start + self.nb];
                let mut line =
                    cis(ho * (c0 * t_c + c1 * (t_c * t_c / g.duration - t_c)) + chirp_const);
                let advance = cis(ho * c0_step * t_c);
                // The line's frequency in bins, f0 + j df along the row: runs of one nearest bin.
                let f0 = ho * (c0 + c1 * u) / self.b;
                let df = ho * c0_step / self.b;
                let mut j = 0;
                while j < n {
                    let q = (f0 + j as f64 * df + 0.5).floor();
                    let end = (((q + 0.5 - f0) / df).ceil() as usize).clamp(j + 1, n);
                    if q >= 0.0 && (q as usize) < self.nb {
                        // The bin's phase reference at the segment's start: q b T_seg / 2 turns
                        // at its centre.
                        let reference = row[q as usize] * cis(-0.5 * q * self.b * t_seg);
                        for sum in &mut sums[j..end] {
                            *sum += reference * line;
                            line *= advance;
                        }
                    } else {
                        for _ in j..end {
                            line *= advance;
                        }
                    }
                    j = end;
                }
            }
            for (o, z) in out.iter_mut().zip(sums.iter()) {
                *o += z.norm_sqr() / self.k as f64;
            }
        }
    }

    /// The fine slope of largest stitched statistic around family `fam`'s candidates: on the
    /// fine grid, slopes and mean speeds within [`WINDOW`] coarse steps of each.
    fn best_fine_cell(&self, g: &Grid<'_>, fam: usize) -> Option<i64> {
        let order = g.orders[fam];
        let (n, step) = (g.slopes(order), g.step(order));
        let bin = g.fs / g.len as f64;
        let d1 = self.slope_step(g, order);
        let d0 = 0.5 * d1;
        let (mut out, mut sums) = (Vec::new(), Vec::new());
        let mut best = (f64::NEG_INFINITY, None);
        for (_, c0, c1) in self.candidates(g, fam) {
            let i0 = (((c1 - WINDOW * d1) / step).floor() as i64).max(-n);
            let i1 = (((c1 + WINDOW * d1) / step).ceil() as i64).min(n);
            for i in i0..=i1 {
                let c1f = i as f64 * step;
                let Some((k0, k1)) = g.bins(order, c1f) else {
                    continue;
                };
                let ka = ((order * (c0 - WINDOW * d0) / bin).floor() as usize).max(k0);
                let kb = ((order * (c0 + WINDOW * d0) / bin).ceil() as usize).min(k1);
                if ka > kb {
                    continue;
                }
                self.stitched_row(g, order, c1f, (ka, kb), &mut out, &mut sums);
                for &v in &out {
                    if v > best.0 {
                        best = (v, Some(i));
                    }
                }
            }
        }
        best.1
    }
}

/// The bin offsets ⌊(ρ + j·h) / H⌋ of harmonic h < H's line along a Hough row of `len` cells,
/// for every ρ in 0..H (`[ρ · len + j]`): with c₀ on steps that move the top harmonic one bin,
/// harmonic h moves h/H bins per step.
fn strides(h: usize, hs: usize, len: usize) -> Vec<u32> {
    (0..hs)
        .flat_map(|rho| (0..len).map(move |j| ((rho + j * h) / hs) as u32))
        .collect()
}

/// Adds to `acc[j]` the power of `row` at bin ⌊`off` + j·h/H⌋ (0 beyond the row), `strides`
/// harmonic h's [`strides`] (empty for the top harmonic: one shifted slice). With a = ⌊H·off⌋,
/// ⌊off + j h/H⌋ = ⌊(a + j h)/H⌋ = a div H + ⌊(a mod H + j h)/H⌋, since a + j h is an integer.
fn add_row(acc: &mut [f64], row: &[f64], off: f64, hs: usize, strides: &[u32]) {
    if strides.is_empty() {
        // The top harmonic: ⌊off + j⌋ = ⌊off⌋ + j.
        let base = off.max(0.0) as usize;
        let r = &row[base.min(row.len())..];
        for (d, &v) in acc.iter_mut().zip(r) {
            *d += v;
        }
        return;
    }
    let a = (off * hs as f64).floor().max(0.0) as usize;
    let (alpha, rho) = (a / hs, a % hs);
    let r = &row[alpha.min(row.len())..];
    let len = strides.len() / hs;
    let t = &strides[rho * len..rho * len + acc.len()];
    let lim = t.partition_point(|&v| (v as usize) < r.len());
    for (d, &v) in acc[..lim].iter_mut().zip(&t[..lim]) {
        *d += r[v as usize];
    }
}

/// The coarse stage's geometry with `k` segments.
#[derive(Debug, Clone, Copy)]
struct Segments {
    /// Segments.
    k: usize,
    /// Samples per segment.
    l: usize,
    /// Length of a segment's padded FFT.
    ls: usize,
    /// Its bin width, Hz.
    b: f64,
    /// Rate step of the shared grid (Hz at the record's ends, as h·O·c₁).
    da: f64,
    /// Rates on either side of 0.
    rates: i64,
    /// Bins kept per spectrum.
    nb: usize,
}

impl Segments {
    fn new(g: &Grid<'_>, k: usize) -> Self {
        let l = g.y.len() / k;
        let ls = (4 * l).next_power_of_two();
        let b = g.fs / ls as f64;
        let t_seg = l as f64 / g.fs;
        // A residual rate δ leaves a quadratic phase of 2π δ (T_seg/2)² / T at a segment's
        // ends: at most π/4 with the nearest rate of a grid T / T_seg² apart.
        let da = g.duration / (t_seg * t_seg);
        let top = g.hs as f64 * g.orders.iter().fold(0.0f64, |a, &v| a.max(v));
        Self {
            k,
            l,
            ls,
            b,
            da,
            rates: (top * g.reach / da).ceil() as i64,
            nb: ((top * g.hi / b).ceil() as usize + 2).min(ls / 2),
        }
    }

    /// The spectra's size: rates × segments × bins.
    fn size(&self) -> usize {
        (2 * self.rates as usize + 1) * self.k * self.nb
    }

    /// The additions of the Hough sum: cells (c₀ × c₁ on grids of a quarter and half a segment
    /// bin at the top harmonic) times segments and harmonics.
    fn hough_work(&self, g: &Grid<'_>) -> f64 {
        g.orders
            .iter()
            .map(|&order| {
                let d1 = 2.0 * self.b / (g.hs as f64 * order);
                let c1_cells = 2.0 * g.reach / d1 + 1.0;
                let c0_cells = (g.hi - g.lo) / (0.5 * d1) + 1.0;
                c1_cells * c0_cells
            })
            .sum::<f64>()
            * (self.k * g.hs) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An impulse train's squared envelope through a 2:1 run-up, 15 → 30 Hz over `duration_s`
    /// at `fs`: order 3.58 and its next two harmonics, and noise (variance 1/3).
    pub(super) fn train(duration_s: f64, fs: f64, amplitude: f64, seed: u64) -> Vec<f64> {
        let n = (duration_s * fs) as usize;
        let mut s = seed;
        let slope = 15.0 / duration_s;
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let th = 15.0 * t + 0.5 * slope * t * t;
                let ph = std::f64::consts::TAU * 3.58 * th;
                let noise: f64 = (0..4).map(|_| bearing_testkit::lcg_uniform(&mut s)).sum();
                amplitude * (ph.cos() + 0.6 * (2.0 * ph).cos() + 0.3 * (3.0 * ph).cos()) + noise
            })
            .collect()
    }

    fn options() -> TrackOptions {
        TrackOptions {
            min_rpm: 600.0,
            max_rpm: 2400.0,
            ..TrackOptions::default()
        }
    }

    const ORDERS: [f64; 2] = [3.58, 5.42];

    fn exhaustive(y: &[f64], fs: f64) -> Best {
        let g = Grid::new(y, fs, &options(), &ORDERS, 3);
        let mut best = Best::none(g.cells());
        scan_every_slope(&g, &mut Fine::new(g.len), &mut best);
        best
    }

    /// log₁₀ of the union bound of `b` (3 harmonics): M · Q_3(S).
    fn bound_log10(b: &Best) -> f64 {
        let s = b.statistic;
        (b.cells.ln() - s + (1.0 + s + 0.5 * s * s).ln()) / std::f64::consts::LN_10
    }

    #[test]
    fn coarse_to_fine_ends_on_the_exhaustive_scans_cell_whenever_it_is_significant() {
        // 4 s at 1400 Hz (the work is above the exhaustive limit): trains from well above the
        // noise down to below what the search may call. Wherever the exhaustive scan's best
        // cell would set the speed (bound <= 1e-4), the coarse-to-fine search ends on it, bit
        // for bit, at the true speed; it never states a larger statistic than the fine grid
        // holds.
        let mut significant = 0;
        for (amplitude, seed) in [
            (0.3, 1),
            (0.08, 2),
            (0.08, 3),
            (0.075, 7),
            (0.075, 8),
            (0.07, 4),
            (0.07, 5),
            (0.06, 6),
        ] {
            let fs = 1400.0;
            let y = train(4.0, fs, amplitude, seed);
            let g = Grid::new(&y, fs, &options(), &ORDERS, 3);
            let work = g.exhaustive_work();
            assert!(work > EXHAUSTIVE_WORK, "{work:e}");
            let fast = family_search(&y, fs, &options(), &ORDERS, 3).unwrap();
            let slow = exhaustive(&y, fs);
            let bound = bound_log10(&slow);
            eprintln!("{amplitude}: bound 1e{bound:.1}\n  fast {fast:?}\n  slow {slow:?}");
            assert!(fast.segments >= 4 && fast.cells == slow.cells);
            assert!(fast.statistic <= slow.statistic, "{fast:?} {slow:?}");
            if bound <= -4.0 {
                significant += 1;
                assert_eq!(
                    (fast.statistic, fast.family, fast.c),
                    (slow.statistic, slow.family, slow.c)
                );
                // Mean speed 22.5 Hz, slope 7.5 Hz over u in [-1, 1].
                let [c0, c1] = fast.c;
                assert!(
                    (c0 - 22.5).abs() < 0.05 && (c1 - 7.5).abs() < 0.1,
                    "{fast:?}"
                );
            }
        }
        assert!(significant >= 4, "{significant}");
    }

    #[test]
    fn the_hough_work_is_bounded_however_long_the_record() {
        // 10 s (the bench's envelope) and 60 s at 2 kHz over 600–2400 rpm: the segments
        // multiply until the sum fits, and the spectra stay within four fine FFTs.
        for n in [20_000, 120_000] {
            let y = vec![0.0; n];
            let g = Grid::new(&y, 2000.0, &options(), &ORDERS, 3);
            let c = Coarse::new(&g);
            let w = Segments::new(&g, c.k).hough_work(&g);
            assert!(w <= COARSE_WORK, "{} segments: {w:e}", c.k);
            assert!(c.z.len() <= 4 * g.len, "{} of {}", c.z.len(), g.len);
        }
    }
}
