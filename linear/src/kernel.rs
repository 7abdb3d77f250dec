//! The propagator's inner loops, compiled twice: for the baseline target and, picked at
//! run time, for x86-64 CPUs with AVX2 and FMA (some 2-4 times faster on the dense
//! matrix-vector products that dominate a step).
//!
//! The FMA build rounds each `a * b + c` once instead of twice, so its results differ from
//! the baseline build's in the last bits. Within one process the choice is fixed, so runs
//! and snapshot continuations are bit for bit reproducible on one machine.

/// Rows per block of a [`Blocked`] matrix.
pub(crate) const LANES: usize = 8;
/// Independent accumulators per block (columns are dealt round-robin), enough to hide the
/// latency of dependent multiply-adds.
const CHAINS: usize = 4;

/// A dense matrix stored for `y = A x`: blocks of [`LANES`] rows (the last one padded with
/// zero rows), each block column-major, so a block's partial sums stay in registers.
#[derive(Debug, Clone)]
pub(crate) struct Blocked {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Blocked {
    pub(crate) fn from_fn(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> Self {
        let blocks = rows.div_ceil(LANES);
        let mut data = vec![0.0; blocks * cols * LANES];
        for b in 0..blocks {
            for j in 0..cols {
                for l in 0..LANES {
                    let i = b * LANES + l;
                    if i < rows {
                        data[(b * cols + j) * LANES + l] = f(i, j);
                    }
                }
            }
        }
        Blocked { rows, cols, data }
    }

    pub(crate) fn rows(&self) -> usize {
        self.rows
    }

    /// Number of row blocks (the last one may be padded).
    pub(crate) fn blocks(&self) -> usize {
        self.rows.div_ceil(LANES)
    }

    /// Row `i` of the matrix.
    pub(crate) fn row(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        let (b, l) = (i / LANES, i % LANES);
        (0..self.cols).map(move |j| self.data[(b * self.cols + j) * LANES + l])
    }
}

/// `a * b + c`, fused or not.
trait MulAdd {
    fn ma(a: f64, b: f64, c: f64) -> f64;
}

struct Separate;
impl MulAdd for Separate {
    #[inline(always)]
    fn ma(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

#[cfg(target_arch = "x86_64")]
struct Fused;
#[cfg(target_arch = "x86_64")]
impl MulAdd for Fused {
    #[inline(always)]
    fn ma(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// Which build of the kernels runs on this CPU (decided once per propagator).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2Fma,
    /// The same fused arithmetic on 512-bit registers: every lane does exactly the
    /// operations of [`Isa::Avx2Fma`], so the results are the same bits, only faster.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    pub(crate) fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                if std::is_x86_feature_detected!("avx512f") {
                    return Isa::Avx512;
                }
                return Isa::Avx2Fma;
            }
        }
        Isa::Baseline
    }
}

/// `y = A [x; extra]` (y.len() == A.rows(), x.len() + extra.len() == A.cols()).
#[inline]
pub(crate) fn gemv(isa: Isa, a: &Blocked, x: &[f64], extra: &[f64], y: &mut [f64]) {
    gemv_blocks(isa, a, 0..a.blocks(), x, extra, y)
}

/// Rows `blocks.start * LANES ..` of `A [x; extra]` up to the end of block `blocks.end - 1`
/// or of A, into `y` (of exactly that length). Every row is computed as in [`gemv`], bit
/// for bit: a row's result depends only on its own coefficients.
#[inline]
pub(crate) fn gemv_blocks(
    isa: Isa,
    a: &Blocked,
    blocks: std::ops::Range<usize>,
    x: &[f64],
    extra: &[f64],
    y: &mut [f64],
) {
    assert!(
        blocks.start <= blocks.end
            && blocks.end <= a.blocks()
            && y.len() == (blocks.end * LANES).min(a.rows) - (blocks.start * LANES).min(a.rows)
            && x.len() + extra.len() == a.cols,
        "gemv dimensions"
    );
    let stride = a.cols * LANES;
    let data = &a.data[blocks.start * stride..blocks.end * stride];
    match isa {
        Isa::Baseline => gemv_impl::<Separate>(a.cols, data, x, extra, y),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx2Fma` is only ever produced by `Isa::detect` after checking that
        // the CPU supports both features.
        Isa::Avx2Fma => unsafe { gemv_avx2(a.cols, data, x, extra, y) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, for AVX-512F as well.
        Isa::Avx512 => unsafe { gemv_avx512(a.cols, data, x, extra, y) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn gemv_avx2(cols: usize, data: &[f64], x: &[f64], extra: &[f64], y: &mut [f64]) {
    gemv_impl::<Fused>(cols, data, x, extra, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn gemv_avx512(cols: usize, data: &[f64], x: &[f64], extra: &[f64], y: &mut [f64]) {
    gemv_impl::<Fused>(cols, data, x, extra, y)
}

#[inline(always)]
fn gemv_impl<F: MulAdd>(cols: usize, data: &[f64], x: &[f64], extra: &[f64], y: &mut [f64]) {
    let stride = cols * LANES;
    for (yb, block) in y.chunks_mut(LANES).zip(data.chunks_exact(stride)) {
        let mut acc = [[0.0_f64; LANES]; CHAINS];
        let (head, tail) = block.split_at(x.len() * LANES);
        accumulate::<F>(&mut acc, head, x);
        accumulate::<F>(&mut acc, tail, extra);
        let mut sum = acc[0];
        for chain in &acc[1..] {
            for l in 0..LANES {
                sum[l] += chain[l];
            }
        }
        yb.copy_from_slice(&sum[..yb.len()]);
    }
}

#[inline(always)]
fn accumulate<F: MulAdd>(acc: &mut [[f64; LANES]; CHAINS], cols: &[f64], x: &[f64]) {
    let mut groups = cols.chunks_exact(LANES * CHAINS);
    let mut xs = x.chunks_exact(CHAINS);
    for (g, s) in groups.by_ref().zip(xs.by_ref()) {
        for c in 0..CHAINS {
            let col = &g[c * LANES..(c + 1) * LANES];
            let v = s[c];
            for l in 0..LANES {
                acc[c][l] = F::ma(col[l], v, acc[c][l]);
            }
        }
    }
    for (col, &v) in groups.remainder().chunks_exact(LANES).zip(xs.remainder()) {
        for l in 0..LANES {
            acc[0][l] = F::ma(col[l], v, acc[0][l]);
        }
    }
}

/// Whether every `|x_i| < t` (false for a NaN), branch-free.
#[inline]
pub(crate) fn all_below(isa: Isa, x: &[f64], t: f64) -> bool {
    match isa {
        Isa::Baseline => all_below_impl(x, t),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gemv`.
        Isa::Avx2Fma => unsafe { all_below_avx2(x, t) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gemv`.
        Isa::Avx512 => unsafe { all_below_avx512(x, t) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn all_below_avx2(x: &[f64], t: f64) -> bool {
    all_below_impl(x, t)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn all_below_avx512(x: &[f64], t: f64) -> bool {
    all_below_impl(x, t)
}

/// `x.iter().all(|v| v.abs() < t)`, with the failures counted in 64-bit lanes (a fold of
/// `bool`s vectorises with packing steps) and no early exit.
#[inline(always)]
fn all_below_impl(x: &[f64], t: f64) -> bool {
    let failures = x.iter().fold(0u64, |n, v| {
        let below = v.abs() < t; // false for a NaN
        n | u64::from(!below)
    });
    failures == 0
}

/// The smallest of `values` by `<` (a NaN is never kept; infinity when there is nothing
/// else), in [`MIN_CHAINS`] chains: chain `l` sees `values[l], values[l + MIN_CHAINS], ..`.
/// Only comparisons, so every build gives the same value; which of two equal values (+0
/// and -0) is kept is left to the caller.
#[inline]
pub(crate) fn min_chains(isa: Isa, values: &[f64]) -> f64 {
    match isa {
        Isa::Baseline => min_chains_impl(values),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gemv`.
        Isa::Avx2Fma => unsafe { min_chains_avx2(values) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gemv`.
        Isa::Avx512 => unsafe { min_chains_avx512(values) },
    }
}

/// Chains of [`min_chains`].
const MIN_CHAINS: usize = 8;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn min_chains_avx2(values: &[f64]) -> f64 {
    min_chains_impl(values)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn min_chains_avx512(values: &[f64]) -> f64 {
    min_chains_impl(values)
}

#[inline(always)]
fn min_chains_impl(values: &[f64]) -> f64 {
    #[inline(always)]
    fn lower(m: f64, v: f64) -> f64 {
        if v < m {
            v
        } else {
            m
        }
    }
    let mut m = [f64::INFINITY; MIN_CHAINS];
    let mut chunks = values.chunks_exact(MIN_CHAINS);
    for c in chunks.by_ref() {
        for l in 0..MIN_CHAINS {
            m[l] = lower(m[l], c[l]);
        }
    }
    for (l, &v) in chunks.remainder().iter().enumerate() {
        m[l] = lower(m[l], v);
    }
    m.iter().copied().fold(f64::INFINITY, lower)
}

/// Per-mode first-order-hold coefficients, structure of arrays (see `propagate`).
#[derive(Debug, Clone)]
pub(crate) struct ModalCoefficients {
    pub(crate) a11: Vec<f64>,
    pub(crate) a12: Vec<f64>,
    pub(crate) a21: Vec<f64>,
    pub(crate) a22: Vec<f64>,
    pub(crate) b0q: Vec<f64>,
    pub(crate) b1q: Vec<f64>,
    pub(crate) b0v: Vec<f64>,
    pub(crate) b1v: Vec<f64>,
}

/// One modal step: modal forces `p0 = F w0`, `p1 = F w1` (F column-major n x r), then
/// `eta' = a11 eta + a12 etad + b0q p0 + b1q p1`, `etad' = a21 eta + a22 etad + b0v p0 +
/// b1v p1`, from `state` into `next` (2 n each). `scratch` holds 2 n.
#[inline]
pub(crate) fn modal_step(
    isa: Isa,
    c: &ModalCoefficients,
    force: &[f64],
    w0: &[f64],
    w1: &[f64],
    state: &[f64],
    next: &mut [f64],
    scratch: &mut [f64],
) {
    match isa {
        Isa::Baseline => modal_step_impl::<Separate>(c, force, w0, w1, state, next, scratch),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gemv`.
        Isa::Avx2Fma => unsafe { modal_step_avx2(c, force, w0, w1, state, next, scratch) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gemv`.
        Isa::Avx512 => unsafe { modal_step_avx512(c, force, w0, w1, state, next, scratch) },
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn modal_step_avx2(
    c: &ModalCoefficients,
    force: &[f64],
    w0: &[f64],
    w1: &[f64],
    state: &[f64],
    next: &mut [f64],
    scratch: &mut [f64],
) {
    modal_step_impl::<Fused>(c, force, w0, w1, state, next, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn modal_step_avx512(
    c: &ModalCoefficients,
    force: &[f64],
    w0: &[f64],
    w1: &[f64],
    state: &[f64],
    next: &mut [f64],
    scratch: &mut [f64],
) {
    modal_step_impl::<Fused>(c, force, w0, w1, state, next, scratch)
}

#[inline(always)]
fn modal_step_impl<F: MulAdd>(
    c: &ModalCoefficients,
    force: &[f64],
    w0: &[f64],
    w1: &[f64],
    state: &[f64],
    next: &mut [f64],
    scratch: &mut [f64],
) {
    let n = c.a11.len();
    let (p0, p1) = scratch.split_at_mut(n);
    let (p0, p1) = (&mut p0[..n], &mut p1[..n]);
    p0.fill(0.0);
    p1.fill(0.0);
    for ((f, &a), &b) in force.chunks_exact(n).zip(w0).zip(w1) {
        for i in 0..n {
            p0[i] = F::ma(f[i], a, p0[i]);
            p1[i] = F::ma(f[i], b, p1[i]);
        }
    }
    let (eta, etad) = state.split_at(n);
    let (eta, etad) = (&eta[..n], &etad[..n]);
    let (eta_next, etad_next) = next.split_at_mut(n);
    let (eta_next, etad_next) = (&mut eta_next[..n], &mut etad_next[..n]);
    let (a11, a12, a21, a22) = (&c.a11[..n], &c.a12[..n], &c.a21[..n], &c.a22[..n]);
    let (b0q, b1q, b0v, b1v) = (&c.b0q[..n], &c.b1q[..n], &c.b0v[..n], &c.b1v[..n]);
    for i in 0..n {
        let (e, v) = (eta[i], etad[i]);
        eta_next[i] = F::ma(
            a11[i],
            e,
            F::ma(a12[i], v, F::ma(b0q[i], p0[i], b1q[i] * p1[i])),
        );
        etad_next[i] = F::ma(
            a21[i],
            e,
            F::ma(a22[i], v, F::ma(b0v[i], p0[i], b1v[i] * p1[i])),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocked_gemv_matches_a_plain_product() {
        for (rows, cols, split) in [(1, 1, 1), (7, 3, 2), (53, 45, 45), (90, 94, 90), (17, 9, 0)] {
            let f = |i: usize, j: usize| ((i * 31 + j * 17) % 13) as f64 - 6.0 + 0.25 * j as f64;
            let a = Blocked::from_fn(rows, cols, f);
            let v: Vec<f64> = (0..cols).map(|j| 1.0 + 0.5 * j as f64).collect();
            let (x, extra) = v.split_at(split);
            for isa in [Isa::Baseline, Isa::detect()] {
                let mut y = vec![f64::NAN; rows];
                gemv(isa, &a, x, extra, &mut y);
                for (i, yi) in y.iter().enumerate() {
                    let e: f64 = (0..cols).map(|j| f(i, j) * v[j]).sum();
                    // Small integers and quarters: every partial sum is exact.
                    assert_eq!(*yi, e, "{rows}x{cols} row {i}");
                }
            }
        }
    }

    /// The bit-pattern form of the bound check is `|v| < t` for every value, every build.
    #[test]
    fn all_below_is_the_plain_comparison() {
        let vals = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            2.5e300,
            -2.5e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        let bounds = [
            1.0,
            2.5e300,
            3e300,
            f64::MAX,
            f64::INFINITY,
            5e-324,
            0.0,
            -1.0,
            f64::NAN,
        ];
        for &t in &bounds {
            for len in 0..4 {
                for start in 0..vals.len() {
                    let x: Vec<f64> = (0..len)
                        .map(|k| vals[(start + 3 * k) % vals.len()])
                        .collect();
                    let plain = x.iter().all(|v| v.abs() < t);
                    for isa in [Isa::Baseline, Isa::detect()] {
                        assert_eq!(all_below(isa, &x, t), plain, "{x:?} < {t}");
                    }
                }
            }
            let long: Vec<f64> = (0..45).map(|k| (k as f64 - 20.0) * 1e299).collect();
            for isa in [Isa::Baseline, Isa::detect()] {
                assert_eq!(all_below(isa, &long, t), long.iter().all(|v| v.abs() < t));
            }
        }
    }

    /// The 512-bit build does per lane exactly what the AVX2 one does: the same bits.
    /// Only a CPU with AVX-512F can run it, so it is left out of a plain `cargo test` and
    /// fails where it cannot check anything; `.ci/run` runs it when the CPU has AVX-512F
    /// (`cargo test -p hangoff-linear --release --lib -- --ignored avx512`).
    #[cfg(target_arch = "x86_64")]
    #[test]
    #[ignore = "needs a CPU with AVX-512F (.ci/run runs it on one)"]
    fn avx512_and_avx2_kernels_give_the_same_bits() {
        assert_eq!(Isa::detect(), Isa::Avx512, "this CPU has no AVX-512F: the 512-bit kernels cannot be compared here");
        let f = |i: usize, j: usize| ((i as f64 + 1.3) * (j as f64 * 0.71 + 0.2)).sin() / 3.0;
        for (rows, cols, split) in [(53, 45, 45), (90, 94, 90), (17, 9, 3), (8, 1, 0)] {
            let a = Blocked::from_fn(rows, cols, f);
            let v: Vec<f64> = (0..cols).map(|j| (j as f64 * 1.7).cos()).collect();
            let (x, extra) = v.split_at(split);
            let mut y2 = vec![0.0; rows];
            let mut y5 = vec![0.0; rows];
            gemv(Isa::Avx2Fma, &a, x, extra, &mut y2);
            gemv(Isa::Avx512, &a, x, extra, &mut y5);
            assert_eq!(
                y2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                y5.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            // Block ranges give the rows of the whole product.
            for b0 in 0..a.blocks() {
                for b1 in b0..=a.blocks() {
                    let (r0, r1) = ((b0 * LANES).min(rows), (b1 * LANES).min(rows));
                    let mut part = vec![0.0; r1 - r0];
                    gemv_blocks(Isa::Avx512, &a, b0..b1, x, extra, &mut part);
                    assert_eq!(part, y2[r0..r1]);
                }
            }
        }
        let n = 45;
        let c = ModalCoefficients {
            a11: (0..n).map(|i| (i as f64 * 0.3).cos()).collect(),
            a12: (0..n).map(|i| (i as f64 * 0.5).sin()).collect(),
            a21: (0..n).map(|i| -(i as f64 * 0.7).sin()).collect(),
            a22: (0..n).map(|i| (i as f64 * 0.2).cos()).collect(),
            b0q: (0..n).map(|i| 1e-3 * (i as f64 + 1.0).recip()).collect(),
            b1q: (0..n).map(|i| 2e-4 * (i as f64 + 2.0).recip()).collect(),
            b0v: (0..n).map(|i| 3e-3 * (i as f64 + 1.5).recip()).collect(),
            b1v: (0..n).map(|i| 4e-4 * (i as f64 + 0.5).recip()).collect(),
        };
        let force: Vec<f64> = (0..3 * n).map(|k| (k as f64 * 0.13).sin()).collect();
        let (w0, w1) = ([0.3, -1.2, 0.7], [0.01, 0.2, -0.05]);
        let start: Vec<f64> = (0..2 * n).map(|k| (k as f64 * 0.41).cos()).collect();
        let (mut s2, mut s5) = (start.clone(), start);
        let (mut scratch, mut next) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        for _ in 0..5 {
            modal_step(Isa::Avx2Fma, &c, &force, &w0, &w1, &s2, &mut next, &mut scratch);
            std::mem::swap(&mut s2, &mut next);
            modal_step(Isa::Avx512, &c, &force, &w0, &w1, &s5, &mut next, &mut scratch);
            std::mem::swap(&mut s5, &mut next);
        }
        assert_eq!(
            s2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            s5.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}
