//! The one pass of raw moments behind the weighted cross-covariance, four points at a time.
//!
//! Lane k of every sum takes points 4i + k; the lanes are added as (l0 + l1) + (l2 + l3), and the
//! last n mod 4 points are added one by one after that. A batch of problems streams its points
//! from memory once, and this loop is what has to keep up with that: on x86_64 with AVX (chosen at
//! run time) four points are loaded at once (f32 widened to f64) and their axes separated with
//! vector shuffles; elsewhere the same operations run on arrays. Both do the same IEEE operations
//! in the same order (no FMA), so they give the same bits, which a test checks.

/// Point coordinates the moment loop reads: f32 or f64.
pub trait Coordinate: Copy + Into<f64> + Sync + sealed::Sealed {
    /// The coordinates as their own type, for the vector loop that reads them in place.
    #[doc(hidden)]
    fn problem<'a>(
        src: &'a [[Self; 3]],
        dst: &'a [[Self; 3]],
        weights: Option<&'a [Self]>,
    ) -> Problem<'a>;
}

/// One problem's points and weights by their coordinate type.
#[doc(hidden)]
pub enum Problem<'a> {
    F32(&'a [[f32; 3]], &'a [[f32; 3]], Option<&'a [f32]>),
    F64(&'a [[f64; 3]], &'a [[f64; 3]], Option<&'a [f64]>),
}

/// `Coordinate` for a float type whose problems are the `Problem` variant named.
macro_rules! coordinate {
    ($t:ty, $variant:ident) => {
        impl Coordinate for $t {
            fn problem<'a>(
                src: &'a [[$t; 3]],
                dst: &'a [[$t; 3]],
                weights: Option<&'a [$t]>,
            ) -> Problem<'a> {
                Problem::$variant(src, dst, weights)
            }
        }
        impl sealed::Sealed for $t {}
    };
}

coordinate!(f32, F32);
coordinate!(f64, F64);

mod sealed {
    pub trait Sealed {}
}

/// The sums of one pass over the point pairs, taken about `(s0, d0)`.
#[derive(Debug)]
pub(super) struct RawMoments {
    pub wsum: f64,
    pub wmin: f64,
    pub positive: usize,
    /// `sum w (s - s0)`.
    pub ms: [f64; 3],
    /// `sum w (d - d0)`.
    pub md: [f64; 3],
    /// Row r, column c: `sum w (s - s0)_r (d - d0)_c`.
    pub msd: [[f64; 3]; 3],
}

const LANES: usize = 4;
type Lanes = [f64; LANES];

/// The per-lane partial sums.
struct LaneSums {
    w: Lanes,
    wmin: Lanes,
    positive: Lanes,
    s: [Lanes; 3],
    d: [Lanes; 3],
    sd: [[Lanes; 3]; 3],
}

/// `a < b ? a : b`, the comparison the vector minimum makes.
fn lesser(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

impl LaneSums {
    fn new() -> Self {
        Self {
            w: [0.0; LANES],
            wmin: [f64::INFINITY; LANES],
            positive: [0.0; LANES],
            s: [[0.0; LANES]; 3],
            d: [[0.0; LANES]; 3],
            sd: [[[0.0; LANES]; 3]; 3],
        }
    }

    /// Four point pairs, axis by axis and already taken about the origin, with their weights.
    fn add(&mut self, s: &[Lanes; 3], d: &[Lanes; 3], w: &Lanes) {
        let accumulate =
            |acc: &mut Lanes, x: Lanes| acc.iter_mut().zip(x).for_each(|(a, v)| *a += v);
        accumulate(&mut self.w, *w);
        for (m, &wk) in self.wmin.iter_mut().zip(w) {
            *m = lesser(*m, wk);
        }
        accumulate(
            &mut self.positive,
            w.map(|v| if v > 0.0 { 1.0 } else { 0.0 }),
        );
        for r in 0..3 {
            let ws: Lanes = std::array::from_fn(|k| w[k] * s[r][k]);
            accumulate(&mut self.s[r], ws);
            accumulate(&mut self.d[r], std::array::from_fn(|k| w[k] * d[r][k]));
            for (acc, dc) in self.sd[r].iter_mut().zip(d) {
                accumulate(acc, std::array::from_fn(|k| ws[k] * dc[k]));
            }
        }
    }

    /// The lanes added up, then the points past the last whole block one by one.
    fn finish<T: Coordinate>(
        &self,
        src: &[[T; 3]],
        dst: &[[T; 3]],
        weights: Option<&[T]>,
        s0: [f64; 3],
        d0: [f64; 3],
    ) -> RawMoments {
        let sum = |l: &Lanes| (l[0] + l[1]) + (l[2] + l[3]);
        let mut m = RawMoments {
            wsum: sum(&self.w),
            wmin: lesser(
                lesser(self.wmin[0], self.wmin[1]),
                lesser(self.wmin[2], self.wmin[3]),
            ),
            // Whole numbers far below 2^53: exact.
            positive: sum(&self.positive) as usize,
            ms: std::array::from_fn(|r| sum(&self.s[r])),
            md: std::array::from_fn(|r| sum(&self.d[r])),
            msd: std::array::from_fn(|r| std::array::from_fn(|c| sum(&self.sd[r][c]))),
        };
        let about =
            |p: &[T; 3], o: &[f64; 3]| -> [f64; 3] { std::array::from_fn(|a| p[a].into() - o[a]) };
        for i in LANES * (src.len() / LANES)..src.len() {
            let (s, d) = (about(&src[i], &s0), about(&dst[i], &d0));
            let w: f64 = weights.map_or(1.0, |w| w[i].into());
            m.wsum += w;
            m.wmin = lesser(m.wmin, w);
            m.positive += usize::from(w > 0.0);
            for r in 0..3 {
                let ws = w * s[r];
                m.ms[r] += ws;
                m.md[r] += w * d[r];
                for (acc, dc) in m.msd[r].iter_mut().zip(d) {
                    *acc += ws * dc;
                }
            }
        }
        m
    }
}

/// The moments of `src` and `dst` about `(s0, d0)` with `weights` (`None`: 1 for every point).
/// The slices have equal lengths (the caller checks).
pub(super) fn raw_moments<T: Coordinate>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
    s0: [f64; 3],
    d0: [f64; 3],
) -> RawMoments {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the one feature the function is built for.
        return unsafe { avx::raw_moments(T::problem(src, dst, weights), s0, d0) };
    }
    portable(src, dst, weights, s0, d0)
}

/// [`raw_moments`] on arrays, for any coordinate type and CPU.
pub(super) fn portable<T: Coordinate>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
    s0: [f64; 3],
    d0: [f64; 3],
) -> RawMoments {
    let weight = |i: usize| weights.map_or(1.0, |w| w[i].into());
    let about = |p: &[T; 3], o: &[f64; 3], axis: usize| p[axis].into() - o[axis];
    let (src_blocks, _) = src.as_chunks::<LANES>();
    let (dst_blocks, _) = dst.as_chunks::<LANES>();
    let mut sums = LaneSums::new();
    for (b, (sb, db)) in src_blocks.iter().zip(dst_blocks).enumerate() {
        let s: [Lanes; 3] = std::array::from_fn(|a| std::array::from_fn(|k| about(&sb[k], &s0, a)));
        let d: [Lanes; 3] = std::array::from_fn(|a| std::array::from_fn(|k| about(&db[k], &d0, a)));
        let w: Lanes = std::array::from_fn(|k| weight(LANES * b + k));
        sums.add(&s, &d, &w);
    }
    sums.finish(src, dst, weights, s0, d0)
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    use super::{Coordinate, LaneSums, Lanes, Problem, RawMoments, LANES};

    #[target_feature(enable = "avx")]
    fn load2(p: &[f64; 2]) -> __m128d {
        // SAFETY: reads the two values `p` holds.
        unsafe { _mm_loadu_pd(p.as_ptr()) }
    }

    #[target_feature(enable = "avx")]
    fn load4(p: &[f64; 4]) -> __m256d {
        // SAFETY: reads the four values `p` holds.
        unsafe { _mm256_loadu_pd(p.as_ptr()) }
    }

    #[target_feature(enable = "avx")]
    fn load4_f32(p: &[f32; 4]) -> __m256d {
        // SAFETY: reads the four values `p` holds.
        _mm256_cvtps_pd(unsafe { _mm_loadu_ps(p.as_ptr()) })
    }

    #[target_feature(enable = "avx")]
    fn store(v: __m256d) -> Lanes {
        let mut out = [0.0; LANES];
        // SAFETY: writes the four values `out` holds.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
        out
    }

    /// `[x0 y0 x2 y2], [z0 x1 z2 x3], [y1 z1 y3 z3]` -> `[x0..x3], [y0..y3], [z0..z3]`.
    #[target_feature(enable = "avx")]
    fn separate(a: __m256d, b: __m256d, c: __m256d) -> [__m256d; 3] {
        [
            _mm256_shuffle_pd::<0b1010>(a, b),
            _mm256_shuffle_pd::<0b0101>(a, c),
            _mm256_shuffle_pd::<0b1010>(b, c),
        ]
    }

    /// Four f64 points' axes, read as pairs straight into the halves `separate` wants.
    #[target_feature(enable = "avx")]
    fn axes_f64(block: &[[f64; 3]; LANES]) -> [__m256d; 3] {
        let (pairs, _) = block.as_flattened().as_chunks::<2>();
        let join = |lo: &[f64; 2], hi: &[f64; 2]| {
            _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(load2(lo)), load2(hi))
        };
        separate(
            join(&pairs[0], &pairs[3]),
            join(&pairs[1], &pairs[4]),
            join(&pairs[2], &pairs[5]),
        )
    }

    /// Four f32 points' axes: `[x0 y0 z0 x1], [y1 z1 x2 y2], [z2 x3 y3 z3]` widened, then
    /// regrouped by halves.
    #[target_feature(enable = "avx")]
    fn axes_f32(block: &[[f32; 3]; LANES]) -> [__m256d; 3] {
        let (quads, _) = block.as_flattened().as_chunks::<4>();
        let [a, b, c] = [0, 1, 2].map(|i| load4_f32(&quads[i]));
        separate(
            _mm256_permute2f128_pd::<0x30>(a, b),
            _mm256_permute2f128_pd::<0x21>(a, c),
            _mm256_permute2f128_pd::<0x30>(b, c),
        )
    }

    /// [`super::raw_moments`] of `problem`, whichever its coordinate type.
    #[target_feature(enable = "avx")]
    pub(super) fn raw_moments(problem: Problem<'_>, s0: [f64; 3], d0: [f64; 3]) -> RawMoments {
        match problem {
            Problem::F32(s, d, w) => lanes(s, d, w, s0, d0, |b| axes_f32(b), |w| load4_f32(w)),
            Problem::F64(s, d, w) => lanes(s, d, w, s0, d0, |b| axes_f64(b), |w| load4(w)),
        }
    }

    /// [`super::portable`] with the lanes in vector registers; `axes` and `weights4` load a block.
    #[target_feature(enable = "avx")]
    #[inline]
    fn lanes<T: Coordinate>(
        src: &[[T; 3]],
        dst: &[[T; 3]],
        weights: Option<&[T]>,
        s0: [f64; 3],
        d0: [f64; 3],
        axes: impl Fn(&[[T; 3]; LANES]) -> [__m256d; 3],
        weights4: impl Fn(&[T; LANES]) -> __m256d,
    ) -> RawMoments {
        let zero = _mm256_setzero_pd();
        let one = _mm256_set1_pd(1.0);
        let (so, dz) = (s0.map(|v| _mm256_set1_pd(v)), d0.map(|v| _mm256_set1_pd(v)));
        let (mut w_sum, mut w_min, mut positive) = (zero, _mm256_set1_pd(f64::INFINITY), zero);
        let (mut ms, mut md) = ([zero; 3], [zero; 3]);
        let mut msd = [[zero; 3]; 3];
        let (src_blocks, _) = src.as_chunks::<LANES>();
        let (dst_blocks, _) = dst.as_chunks::<LANES>();
        let w_blocks = weights.map(|w| w.as_chunks::<LANES>().0);
        for (b, (sb, db)) in src_blocks.iter().zip(dst_blocks).enumerate() {
            let (sa, da) = (axes(sb), axes(db));
            let s: [__m256d; 3] = std::array::from_fn(|a| _mm256_sub_pd(sa[a], so[a]));
            let d: [__m256d; 3] = std::array::from_fn(|a| _mm256_sub_pd(da[a], dz[a]));
            let w = w_blocks.map_or(one, |wb| weights4(&wb[b]));
            w_sum = _mm256_add_pd(w_sum, w);
            w_min = _mm256_min_pd(w_min, w);
            let above = _mm256_cmp_pd::<_CMP_GT_OQ>(w, zero);
            positive = _mm256_add_pd(positive, _mm256_and_pd(above, one));
            for r in 0..3 {
                let ws = _mm256_mul_pd(w, s[r]);
                ms[r] = _mm256_add_pd(ms[r], ws);
                md[r] = _mm256_add_pd(md[r], _mm256_mul_pd(w, d[r]));
                for c in 0..3 {
                    msd[r][c] = _mm256_add_pd(msd[r][c], _mm256_mul_pd(ws, d[c]));
                }
            }
        }
        let sums = LaneSums {
            w: store(w_sum),
            wmin: store(w_min),
            positive: store(positive),
            s: ms.map(|v| store(v)),
            d: md.map(|v| store(v)),
            sd: msd.map(|row| row.map(|v| store(v))),
        };
        sums.finish(src, dst, weights, s0, d0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The moments as one scalar pass in point order: the reference within rounding.
    fn scalar(
        src: &[[f64; 3]],
        dst: &[[f64; 3]],
        w: &[f64],
        s0: [f64; 3],
        d0: [f64; 3],
    ) -> RawMoments {
        let mut m = RawMoments {
            wsum: 0.0,
            wmin: f64::INFINITY,
            positive: 0,
            ms: [0.0; 3],
            md: [0.0; 3],
            msd: [[0.0; 3]; 3],
        };
        for i in 0..src.len() {
            m.wsum += w[i];
            m.wmin = m.wmin.min(w[i]);
            m.positive += usize::from(w[i] > 0.0);
            for r in 0..3 {
                m.ms[r] += w[i] * (src[i][r] - s0[r]);
                m.md[r] += w[i] * (dst[i][r] - d0[r]);
                for c in 0..3 {
                    m.msd[r][c] += w[i] * (src[i][r] - s0[r]) * (dst[i][c] - d0[c]);
                }
            }
        }
        m
    }

    fn flat(m: &RawMoments) -> Vec<f64> {
        let mut v = vec![m.wsum, m.wmin, m.positive as f64];
        v.extend(m.ms.iter().chain(&m.md).chain(m.msd.as_flattened()));
        v
    }

    #[test]
    fn every_path_gives_the_same_bits_and_the_scalar_sums_within_rounding() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [1usize, 3, 4, 5, 64, 513] {
            for _ in 0..20 {
                let far = rng.random_range(-50.0..50.0);
                let mut point =
                    || -> [f64; 3] { std::array::from_fn(|_| far + rng.random_range(-1.0..1.0)) };
                let src: Vec<[f64; 3]> = (0..n).map(|_| point()).collect();
                let dst: Vec<[f64; 3]> = (0..n).map(|_| point()).collect();
                let w: Vec<f64> = (0..n)
                    .map(|i| if i % 7 == 3 { 0.0 } else { rng.random() })
                    .collect();
                let (s0, d0) = (src[0], dst[0]);
                let bits = |m: &RawMoments| flat(m).iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                for weights in [Some(&w[..]), None] {
                    let fast = raw_moments(&src, &dst, weights, s0, d0);
                    assert_eq!(bits(&fast), bits(&portable(&src, &dst, weights, s0, d0)));
                    let ones = vec![1.0; n];
                    let reference = scalar(&src, &dst, weights.unwrap_or(&ones), s0, d0);
                    for (a, b) in flat(&fast).iter().zip(flat(&reference)) {
                        assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
                    }
                }
                // f32 points give the bits of the same points converted to f64 first.
                let f = |p: &Vec<[f64; 3]>| -> Vec<[f32; 3]> {
                    p.iter().map(|q| q.map(|c| c as f32)).collect()
                };
                let (sf, df) = (f(&src), f(&dst));
                let wf: Vec<f32> = w.iter().map(|&x| x as f32).collect();
                let up = |p: &Vec<[f32; 3]>| -> Vec<[f64; 3]> {
                    p.iter().map(|q| q.map(f64::from)).collect()
                };
                let wu: Vec<f64> = wf.iter().map(|&x| f64::from(x)).collect();
                let (su, du) = (up(&sf), up(&df));
                for weights in [Some(&wf[..]), None] {
                    let fast = bits(&raw_moments(&sf, &df, weights, su[0], du[0]));
                    assert_eq!(fast, bits(&portable(&sf, &df, weights, su[0], du[0])));
                    let wide = weights.map(|_| &wu[..]);
                    assert_eq!(fast, bits(&raw_moments(&su, &du, wide, su[0], du[0])));
                }
            }
        }
    }
}
