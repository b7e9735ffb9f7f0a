//! Spectra: the eight-lane sampled representation carried by paths, and the scene-level spectral
//! functions (constants, RGB upsampled with Jakob–Hanika sigmoid polynomials, tabulated,
//! blackbody, D65) evaluated at a path's wavelengths.
//!
//! Only the film converts to XYZ/RGB (see `film`). Conventions follow Mitsuba 3's spectral variants
//! (`docs/conventions.md` §1–3): 360–830 nm, the CIE 1931 2° 5 nm table, K = 106.7502593994140625.

pub mod blackbody;
pub mod cie;
pub mod rgb2spec;
pub mod sampled;

pub use sampled::{LAMBDA_MAX, LAMBDA_MIN, N_LAMBDA, SampledSpectrum, SampledWavelengths};

/// A spectral function of wavelength (nm), as read from a scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    /// The same value at every wavelength (Mitsuba `uniform`).
    Constant(f32),
    /// `scale · S(λ)` with `S` the sigmoid polynomial of [`rgb2spec::eval_sigmoid`]; times the
    /// normalised D65 illuminant when `illuminant` (Mitsuba's RGB emitter semantics, §3.8).
    Rgb {
        coeffs: [f32; 3],
        scale: f32,
        illuminant: bool,
    },
    /// Piecewise-linear table, zero outside `[lambda[0], lambda[n-1]]` (Mitsuba `irregular`).
    Piecewise(PiecewiseLinear),
    /// Planck's law in W·m⁻²·sr⁻¹·nm⁻¹ (Mitsuba `blackbody`), times `scale`, zero outside 360–830.
    Blackbody { temperature: f32, scale: f32 },
    /// CIE D65 normalised as Mitsuba's `d65` plugin (value 100/98.997… at 560 nm), times `scale`.
    D65 { scale: f32 },
}

impl Spectrum {
    /// Value at one wavelength in nm.
    pub fn eval_one(&self, lambda: f32) -> f32 {
        match self {
            Spectrum::Constant(v) => *v,
            Spectrum::Rgb {
                coeffs,
                scale,
                illuminant,
            } => {
                let s = scale * rgb2spec::eval_sigmoid(*coeffs, lambda);
                if *illuminant {
                    s * cie::d65_norm(lambda)
                } else {
                    s
                }
            }
            Spectrum::Piecewise(p) => p.eval(lambda),
            Spectrum::Blackbody { temperature, scale } => {
                if (LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda) {
                    scale * blackbody::planck(lambda, *temperature)
                } else {
                    0.0
                }
            }
            Spectrum::D65 { scale } => scale * cie::d65_norm(lambda),
        }
    }

    /// Values at a path's wavelengths.
    #[inline]
    pub fn eval(&self, wl: &SampledWavelengths) -> SampledSpectrum {
        match self {
            Spectrum::Constant(v) => SampledSpectrum::splat(*v),
            // The common case (RGB reflectances) in one SIMD evaluation per 4 lanes.
            Spectrum::Rgb {
                coeffs,
                scale,
                illuminant: false,
            } => wl
                .lambda
                .map4(|l| rgb2spec::eval_sigmoid4(*coeffs, l) * *scale),
            // RGB emission (every NEE sample of an RGB light): the same operations as
            // `eval_one`, the sigmoid on 4 lanes at a time.
            Spectrum::Rgb {
                coeffs,
                scale,
                illuminant: true,
            } => {
                let d65 = wl.lambda.map4(cie::d65_norm4);
                wl.lambda
                    .map4(|l| rgb2spec::eval_sigmoid4(*coeffs, l) * *scale)
                    * d65
            }
            // Tabulated (a conductor's η and k: 2 tables looked up 4 times at every vertex on
            // it, in its NEE evaluation and again when it is sampled): memoised per thread.
            Spectrum::Piecewise(p) => p.eval_sampled(wl.lambda),
            // Planck's law (an exp in f64 per lane), evaluated at every light sample of a
            // blackbody emitter at the path's fixed wavelengths: memoised per thread too, keyed
            // by its two parameters.
            Spectrum::Blackbody { temperature, scale } => {
                let key = (temperature.to_bits() as u64) << 32 | scale.to_bits() as u64;
                memo::lookup(memo::BLACKBODY, key, wl.lambda, || {
                    wl.lambda.map(|l| self.eval_one(l))
                })
            }
            // The D65 table at 4 lanes at a time (the same values as `eval_one`).
            Spectrum::D65 { scale } => wl.lambda.map4(|l| cie::d65_norm4(l) * *scale),
        }
    }

    /// Mean value over 360–830 nm (midpoint rule at 1 nm), used to weigh lights by power.
    pub fn mean(&self) -> f32 {
        let n = (LAMBDA_MAX - LAMBDA_MIN) as usize;
        let s: f64 = (0..n)
            .map(|i| self.eval_one(LAMBDA_MIN + i as f32 + 0.5) as f64)
            .sum();
        (s / n as f64) as f32
    }

    /// True when the value is the same at every wavelength.
    pub fn is_constant(&self) -> bool {
        matches!(self, Spectrum::Constant(_))
    }
}

/// A piecewise-linear spectrum over strictly increasing wavelengths, zero outside its range.
#[derive(Clone, Debug)]
pub struct PiecewiseLinear {
    lambda: Vec<f32>,
    values: Vec<f32>,
    /// Search accelerator over `[lambda[0], lambda[n-1]]` in `grid.len()` equal cells: cell c
    /// holds the index of the first node above the cell's start, from which [`Self::eval`]
    /// steps to the exact segment (at most a few nodes; a binary search over a metal's 56 nodes
    /// cost 6 % of a render of `metals.json`).
    grid: Vec<u32>,
    /// Cells per nanometre.
    grid_scale: f32,
    /// Unique per table built ([`PiecewiseLinear::new`]; clones share it, and their values):
    /// the key of [`PiecewiseLinear::eval4`]'s memo, which an address could not be (a table
    /// freed and another built at the same address).
    id: u64,
}

/// Equal tables are equal whatever their ids.
impl PartialEq for PiecewiseLinear {
    fn eq(&self, o: &Self) -> bool {
        self.lambda == o.lambda && self.values == o.values
    }
}

/// The values tabulated spectra and blackbodies last took on this thread, at which eight
/// wavelengths: a path's wavelengths stay the same from vertex to vertex, a BSDF evaluates its
/// tables at a vertex both for next-event estimation and for sampling, and a blackbody light is
/// evaluated at each of its light samples, so most lookups repeat an earlier one.
/// Direct-mapped by key (a table's id, a blackbody's two parameters); an entry is used only for
/// the same kind and key and equal wavelengths (NaN never matches; -0 and +0 compare equal and
/// give the same value), so values are the computed ones bit for bit.
mod memo {
    use super::SampledSpectrum;
    use std::cell::Cell;

    pub const SLOTS: usize = 8;

    /// What a key names: a [`super::PiecewiseLinear`] by its id, or a blackbody by its
    /// temperature and scale (bits).
    pub const TABLE: u32 = 1;
    pub const BLACKBODY: u32 = 2;

    #[derive(Clone, Copy)]
    pub struct Entry {
        /// 0: empty.
        pub kind: u32,
        pub key: u64,
        pub lambda: SampledSpectrum,
        pub value: SampledSpectrum,
    }

    const EMPTY: Entry = Entry {
        kind: 0,
        key: 0,
        lambda: SampledSpectrum::ZERO,
        value: SampledSpectrum::ZERO,
    };

    thread_local! {
        pub static MEMO: [Cell<Entry>; SLOTS] = const { [const { Cell::new(EMPTY) }; SLOTS] };
    }

    pub static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

    /// The memoised value of spectrum (`kind`, `key`) at `lambda`, or `compute()`'s, stored.
    #[inline]
    pub fn lookup(
        kind: u32,
        key: u64,
        lambda: SampledSpectrum,
        compute: impl FnOnce() -> SampledSpectrum,
    ) -> SampledSpectrum {
        MEMO.with(|m| {
            let slot = &m[(key ^ key >> 32) as usize & (SLOTS - 1)];
            let e = slot.get();
            let same = |a: glam::Vec4, b: glam::Vec4| a.cmpeq(b).all();
            if e.kind == kind
                && e.key == key
                && same(e.lambda.0[0], lambda.0[0])
                && same(e.lambda.0[1], lambda.0[1])
            {
                return e.value;
            }
            let value = compute();
            slot.set(Entry {
                kind,
                key,
                lambda,
                value,
            });
            value
        })
    }
}

impl PiecewiseLinear {
    /// `lambda` must be strictly increasing and as long as `values` (at least 2); the scene
    /// parser checks this and reports the JSON path, so here it is only asserted.
    pub fn new(lambda: Vec<f32>, values: Vec<f32>) -> Self {
        assert!(lambda.len() == values.len() && lambda.len() >= 2);
        debug_assert!(lambda.windows(2).all(|w| w[0] < w[1]));
        let n = lambda.len();
        let cells = (4 * n).next_power_of_two().min(4096);
        let span = lambda[n - 1] - lambda[0];
        let grid_scale = if span > 0.0 { cells as f32 / span } else { 0.0 };
        let grid = (0..cells)
            .map(|c| {
                let start = lambda[0] + c as f32 / grid_scale;
                lambda.partition_point(|&x| x <= start) as u32
            })
            .collect();
        Self {
            lambda,
            values,
            grid,
            grid_scale,
            id: memo::NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    /// [`Self::eval`] at a path's wavelengths, through the thread's memo (see [`memo`]).
    #[inline]
    pub fn eval_sampled(&self, lambda: SampledSpectrum) -> SampledSpectrum {
        memo::lookup(memo::TABLE, self.id, lambda, || {
            lambda.map4(|l| self.eval4_direct(l))
        })
    }

    /// [`Self::eval`] at four wavelengths without the memo: each lane's segment found as `eval`
    /// finds it, the grid cells and the interpolation of the four lanes in one pass each (the
    /// same operations, so the same values bit for bit).
    #[inline]
    fn eval4_direct(&self, lambda: glam::Vec4) -> glam::Vec4 {
        use glam::Vec4;
        let n = self.lambda.len();
        let (lo, hi) = (self.lambda[0], self.lambda[n - 1]);
        let inside = lambda.cmpge(Vec4::splat(lo)) & lambda.cmple(Vec4::splat(hi));
        // Cells clamped in f32 (`max` first: a NaN, of an infinite span or a NaN λ, becomes
        // cell 0); any cell is only a first guess of the segment.
        let last = Vec4::splat((self.grid.len() - 1) as f32);
        let cell = ((lambda - Vec4::splat(lo)) * self.grid_scale)
            .max(Vec4::ZERO)
            .min(last);
        let mut i = [0usize; 4];
        for k in 0..4 {
            i[k] = self.segment_from(self.grid[cell[k] as usize] as usize, lambda[k]);
        }
        // Outside lanes interpolate some segment harmlessly and are zeroed at the end.
        let at = |v: &[f32], d: usize| Vec4::from_array(i.map(|i| v[i - d]));
        let (l0, l1) = (at(&self.lambda, 1), at(&self.lambda, 0));
        let t = (lambda - l0) / (l1 - l0);
        let v = at(&self.values, 1) * (Vec4::ONE - t) + at(&self.values, 0) * t;
        Vec4::select(inside, v, Vec4::ZERO)
    }

    /// The index `i` ∈ [1, n − 1] of the segment `[lambda[i-1], lambda[i]]` that [`Self::eval`]
    /// interpolates at `l`: the first node above `l`, clamped (the last segment for the last
    /// node; 1 below the first node or for NaN, which `eval` does not interpolate).
    #[inline(always)]
    fn segment(&self, l: f32) -> usize {
        // A NaN cell (an infinite span) casts to 0.
        let cell = (((l - self.lambda[0]) * self.grid_scale) as usize).min(self.grid.len() - 1);
        self.segment_from(self.grid[cell] as usize, l)
    }

    /// [`Self::segment`] from the guess `i` (a grid cell's), stepped until it is exactly that,
    /// whatever the rounding of the cell.
    #[inline(always)]
    fn segment_from(&self, mut i: usize, l: f32) -> usize {
        let lambda = self.lambda.as_slice();
        // `get` is the loop's bound and the index check at once (i − 1 wraps to None at 0).
        while let Some(&x) = lambda.get(i.wrapping_sub(1))
            && x > l
        {
            i -= 1;
        }
        while let Some(&x) = lambda.get(i)
            && x <= l
        {
            i += 1;
        }
        i.clamp(1, lambda.len() - 1)
    }

    pub fn lambda(&self) -> &[f32] {
        &self.lambda
    }

    pub fn values(&self) -> &[f32] {
        &self.values
    }

    pub fn eval(&self, l: f32) -> f32 {
        let n = self.lambda.len();
        if !(l >= self.lambda[0] && l <= self.lambda[n - 1]) {
            return 0.0;
        }
        let i = self.segment(l);
        let (l0, l1) = (self.lambda[i - 1], self.lambda[i]);
        let t = (l - l0) / (l1 - l0);
        self.values[i - 1] * (1.0 - t) + self.values[i] * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn piecewise_is_zero_outside_and_linear_inside() {
        // docs/conventions.md §3.2: eval at 380/400/575/660 gave 0, 0.1, 0.7, 0.
        let p = PiecewiseLinear::new(vec![400.0, 500.0, 650.0], vec![0.1, 0.5, 0.9]);
        assert_eq!(p.eval(380.0), 0.0);
        assert!((p.eval(400.0) - 0.1).abs() < 1e-6);
        assert!((p.eval(575.0) - 0.7).abs() < 1e-6);
        assert!((p.eval(650.0) - 0.9).abs() < 1e-6);
        assert_eq!(p.eval(660.0), 0.0);
    }

    #[test]
    fn piecewise_grid_search_finds_the_binary_search_segment() {
        // Irregular nodes (a metal table), a two-node table and a clustered one: every lookup
        // must land in the segment a full binary search finds, bit for bit.
        let mut rng = crate::sampling::Rng::from_u64(3);
        let clustered: Vec<f32> = (0..40)
            .map(|i| 400.0 + (i as f32).powi(3) * 0.004)
            .collect();
        for lambda in [
            // Geometric spacing from 299 to 886 nm, as the metal tables (56 nodes).
            (0..56)
                .map(|i| 298.757 * (885.601f32 / 298.757).powf(i as f32 / 55.0))
                .collect(),
            vec![360.0, 830.0],
            clustered,
        ] {
            let values: Vec<f32> = (0..lambda.len()).map(|i| (i * 7 % 11) as f32).collect();
            let p = PiecewiseLinear::new(lambda.clone(), values.clone());
            let (lo, hi) = (lambda[0], lambda[lambda.len() - 1]);
            let mut probes: Vec<f32> = lambda.clone();
            probes.extend(lambda.iter().map(|&l| l.next_up()));
            probes.extend(lambda.iter().map(|&l| l.next_down()));
            probes.extend((0..10_000).map(|_| lo + (hi - lo) * rng.next_1d()));
            for &l in &probes {
                let n = lambda.len();
                let expect = if !(l >= lo && l <= hi) {
                    0.0
                } else {
                    let i = lambda.partition_point(|&x| x <= l).clamp(1, n - 1);
                    let t = (l - lambda[i - 1]) / (lambda[i] - lambda[i - 1]);
                    values[i - 1] * (1.0 - t) + values[i] * t
                };
                assert_eq!(p.eval(l).to_bits(), expect.to_bits(), "λ = {l}");
            }
            // The 4-lane path, memo aside, on the same probes and on the values no table holds.
            probes.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e30]);
            for q in probes.chunks_exact(4) {
                let got = p.eval4_direct(Vec4::from_slice(q));
                for (k, &l) in q.iter().enumerate() {
                    assert_eq!(got[k].to_bits(), p.eval(l).to_bits(), "λ = {l}");
                }
            }
        }
    }

    #[test]
    fn memoised_eval4_is_eval_whatever_the_order_of_lookups() {
        // More tables than memo slots (so ids collide in a slot), clones (which share an id),
        // tables built and dropped in turn, and wavelengths that change, repeat or differ in
        // one lane only: every memoised value must be the one `eval` computes, bit for bit.
        let mut rng = crate::sampling::Rng::from_u64(11);
        let table = |k: usize| {
            let lambda: Vec<f32> = (0..20).map(|i| 360.0 + 25.0 * i as f32).collect();
            let values = (0..20).map(|i| ((i * (k + 3)) % 13) as f32 * 0.1).collect();
            PiecewiseLinear::new(lambda, values)
        };
        let mut tables: Vec<PiecewiseLinear> = (0..3 * memo::SLOTS).map(table).collect();
        tables.push(tables[5].clone());
        let mut lambda = SampledSpectrum::splat(500.0);
        for step in 0..20_000 {
            match rng.next_1d() {
                u if u < 0.4 => {}
                u if u < 0.5 => lambda[0] = 350.0 + 500.0 * rng.next_1d(),
                u if u < 0.6 => lambda[N_LAMBDA - 1] = 350.0 + 500.0 * rng.next_1d(),
                u if u < 0.65 => {
                    // Rebuild one table: its successor must not see its old entries.
                    let k = (rng.next_1d() * tables.len() as f32) as usize % tables.len();
                    tables[k] = table(step % 7);
                }
                _ => lambda = SampledSpectrum::from_fn(|_| 350.0 + 500.0 * rng.next_1d()),
            }
            let p = &tables[(rng.next_1d() * tables.len() as f32) as usize % tables.len()];
            let got = p.eval_sampled(lambda);
            for i in 0..N_LAMBDA {
                assert_eq!(got[i].to_bits(), p.eval(lambda[i]).to_bits(), "step {step}");
            }
        }
    }

    #[test]
    fn memoised_blackbodies_and_tables_are_eval_one_whatever_the_order() {
        // Blackbodies that share a temperature or a scale (their keys differ in half their
        // bits), more of them than memo slots, and tables whose ids could equal a blackbody's
        // key bits, looked up in a random order at changing wavelengths.
        let mut rng = crate::sampling::Rng::from_u64(5);
        let mut spectra: Vec<Spectrum> = Vec::new();
        for t in [2700.0f32, 5500.0, 6500.0, 12000.0] {
            for scale in [1.0f32, 0.5, 1.2e-13] {
                spectra.push(Spectrum::Blackbody {
                    temperature: t,
                    scale,
                });
            }
        }
        for k in 0..6 {
            let lambda = vec![360.0, 500.0 + k as f32, 830.0];
            let values = vec![0.1 * k as f32, 0.7, 0.2];
            spectra.push(Spectrum::Piecewise(PiecewiseLinear::new(lambda, values)));
        }
        let mut wl = SampledWavelengths::sample_visible(0.3);
        for step in 0..20_000 {
            if rng.next_1d() < 0.3 {
                wl = SampledWavelengths::sample_visible(rng.next_1d());
            }
            let s = &spectra[(rng.next_1d() * spectra.len() as f32) as usize % spectra.len()];
            let v = s.eval(&wl);
            for i in 0..4 {
                let expect = s.eval_one(wl.lambda[i]);
                assert_eq!(v[i].to_bits(), expect.to_bits(), "step {step}: {s:?}");
            }
        }
    }

    #[test]
    fn eval_equals_eval_one_lane_by_lane() {
        // The 4-lane fast paths must compute exactly what the scalar definition does.
        let spectra = [
            Spectrum::Constant(0.3),
            Spectrum::from_rgb_reflectance([0.8, 0.3, 0.1]),
            Spectrum::from_rgb_reflectance([0.0, 1.0, 0.0]),
            Spectrum::from_rgb_illuminant([18.387, 13.9873, 6.75357]),
            Spectrum::from_rgb_illuminant([0.0, 0.0, 2.0]),
            Spectrum::Blackbody {
                temperature: 4800.0,
                scale: 0.0016,
            },
            Spectrum::D65 { scale: 2.0 },
            Spectrum::Piecewise(PiecewiseLinear::new(vec![400.0, 700.0], vec![0.2, 0.9])),
        ];
        for u in [0.0, 0.137, 0.5, 0.93] {
            let wl = SampledWavelengths::sample_visible(u);
            for s in &spectra {
                let v = s.eval(&wl);
                for i in 0..4 {
                    assert_eq!(
                        v[i].to_bits(),
                        s.eval_one(wl.lambda[i]).to_bits(),
                        "{s:?} at {}",
                        wl.lambda[i]
                    );
                }
            }
        }
    }
}
