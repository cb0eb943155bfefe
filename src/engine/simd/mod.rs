//! The CPU batch at SIMD width: instances packed N to a vector register, advanced by
//! the same generic step as the scalar reference ([`Swimmer::rk4`]), on a rayon pool over
//! packs.
//!
//! The instruction set is chosen at run time ([`Isa::detect`]): the pack loop is compiled
//! three times, for AVX-512 (8 lanes in a zmm register, `x86::F64x8`), AVX2 with FMA (4 lanes
//! in a ymm, `x86::F64x4`) and the target's baseline (4 lanes as [`Lanes<4>`], loops LLVM
//! turns into SSE2 pairs), and the widest the CPU has runs. A binary built for a generic x86-64 therefore still uses AVX-512 where it is
//! present. Elsewhere the baseline loop runs (what LLVM makes of it for that target).
//!
//! A pack holds N consecutive jobs of one structure (see [`Gather`]); jobs that do not pack
//! (a different set of optional terms, different recorded fins) run on the scalar path, one by
//! one, with the same results. The last pack is padded with copies of its last job, whose
//! results are dropped. A lane that fails (gimbal lock, a non-finite state) is flagged at the
//! step it failed, exactly as the scalar loop flags it, and frozen at its last good state; the
//! other lanes go on.

#[cfg(target_arch = "x86_64")]
mod x86;

use super::metrics::{Accumulator, Windows, step_terms};
use super::{BatchConfig, Job, Outcome, run_one};
use crate::model::num::{Gather, Lanes, Mask, Real, lane_of};
use crate::model::swimmer::idx::PHASE;
use crate::model::swimmer::{Inputs, STATE_LEN, State, StepError, Swimmer};
use rayon::prelude::*;
use std::f64::consts::TAU;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The vector instruction set the pack loop runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Isa {
    /// AVX-512F (with DQ and VL): 8 f64 lanes a vector.
    Avx512,
    /// AVX2 with FMA: 4 f64 lanes a vector.
    Avx2,
    /// The target's baseline: 4 lanes as array loops (SSE2 pairs on x86-64).
    Baseline,
}

impl Isa {
    /// The widest this CPU has (the `CAUDAL_ISA` variable, `avx512`, `avx2` or `baseline`,
    /// narrows it, for comparisons; asking for one the CPU lacks gives the widest it has).
    pub fn detect() -> Self {
        let best = Self::best();
        match std::env::var("CAUDAL_ISA").as_deref() {
            Ok("baseline") => Isa::Baseline,
            Ok("avx2") if best != Isa::Baseline => Isa::Avx2,
            _ => best,
        }
    }

    fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    /// `self`, or `best` where `self` is wider.
    fn within(self, best: Isa) -> Isa {
        let rank = |i: Isa| match i {
            Isa::Baseline => 0,
            Isa::Avx2 => 1,
            Isa::Avx512 => 2,
        };
        if rank(self) > rank(best) { best } else { self }
    }

    /// Instances an f64 pack holds.
    pub fn lanes(self) -> usize {
        self.lanes_of(Precision::F64)
    }

    /// Instances a pack of `precision` holds (the baseline has f64 lanes only).
    pub fn lanes_of(self, precision: Precision) -> usize {
        match (self, precision) {
            (Isa::Avx512, Precision::F64) => 8,
            (Isa::Avx512, Precision::F32) => 16,
            (Isa::Avx2, Precision::F64) => 4,
            (Isa::Avx2, Precision::F32) => 8,
            (Isa::Baseline, _) => 4,
        }
    }

    /// `avx512`, `avx2` or `baseline`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Baseline => "baseline",
        }
    }
}

/// The number type of a pack's lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// f64, the reference's (fits, replays and diagnoses always run in it).
    #[default]
    F64,
    /// f32, as the GPU kernel: twice the lanes a register, for sweeps and optimiser
    /// generations (on AVX-512 and AVX2; the baseline runs f64 lanes). The transcendental
    /// functions are still `math`'s f64 polynomials of each lane.
    F32,
}

impl std::str::FromStr for Precision {
    type Err = String;

    /// `f64` or `f32`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f64" => Ok(Precision::F64),
            "f32" => Ok(Precision::F32),
            _ => Err(format!("`{s}`: expected f64 or f32")),
        }
    }
}

/// Runs every job with the instruction set [`Isa::detect`] picks; `progress` is called with
/// the number of instances finished so far. The outcomes are in the jobs' order.
pub fn run(jobs: &[Job], cfg: &BatchConfig, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    run_with(Isa::detect(), jobs, cfg, progress)
}

/// [`run`] with a given instruction set; one wider than this CPU has is narrowed to the widest
/// it has.
pub fn run_with(
    isa: Isa,
    jobs: &[Job],
    cfg: &BatchConfig,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<Outcome> {
    run_at(isa, Precision::F64, jobs, cfg, progress)
}

/// [`run_with`] in lanes of `precision`.
pub fn run_at(
    isa: Isa,
    precision: Precision,
    jobs: &[Job],
    cfg: &BatchConfig,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<Outcome> {
    let isa = isa.within(Isa::best());
    let n = isa.lanes_of(precision);
    let done = AtomicUsize::new(0);
    let chunks: Vec<&[Job]> = jobs.chunks(n).collect();
    let per: Vec<Vec<Outcome>> = chunks
        .par_iter()
        .map(|chunk| {
            let out = pack(chunk, cfg, isa, precision);
            progress(done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len());
            out
        })
        .collect();
    per.into_iter().flatten().collect()
}

/// One pack, with the lane type of `isa` and `precision`.
fn pack(chunk: &[Job], cfg: &BatchConfig, isa: Isa, precision: Precision) -> Vec<Outcome> {
    #[cfg(target_arch = "x86_64")]
    {
        match (isa, precision) {
            // SAFETY: `run_at` narrowed `isa` to what `Isa::best` found on this CPU.
            (Isa::Avx512, Precision::F64) => return unsafe { pack_avx512(chunk, cfg) },
            // SAFETY: as above.
            (Isa::Avx512, Precision::F32) => return unsafe { pack_avx512_f32(chunk, cfg) },
            // SAFETY: as above.
            (Isa::Avx2, Precision::F64) => return unsafe { pack_avx2(chunk, cfg) },
            // SAFETY: as above.
            (Isa::Avx2, Precision::F32) => return unsafe { pack_avx2_f32(chunk, cfg) },
            (Isa::Baseline, _) => {}
        }
    }
    let _ = (isa, precision);
    pack_in::<Lanes<4>>(chunk, cfg)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
fn pack_avx512_f32(chunk: &[Job], cfg: &BatchConfig) -> Vec<Outcome> {
    pack_in::<x86::F32x16>(chunk, cfg)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn pack_avx2_f32(chunk: &[Job], cfg: &BatchConfig) -> Vec<Outcome> {
    pack_in::<x86::F32x8>(chunk, cfg)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
fn pack_avx512(chunk: &[Job], cfg: &BatchConfig) -> Vec<Outcome> {
    pack_in::<x86::F64x8>(chunk, cfg)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn pack_avx2(chunk: &[Job], cfg: &BatchConfig) -> Vec<Outcome> {
    pack_in::<x86::F64x4>(chunk, cfg)
}

/// One pack: gathered into lanes if its jobs share a structure (padded to a full pack with
/// copies of the last), else one by one on the scalar path.
#[inline(always)]
fn pack_in<V: Real>(chunk: &[Job], cfg: &BatchConfig) -> Vec<Outcome> {
    let lanes: Vec<&Job> = (0..V::LANES)
        .map(|i| &chunk[i.min(chunk.len() - 1)])
        .collect();
    let sw: Option<Swimmer<V>> =
        Swimmer::gather(&lanes.iter().map(|j| &j.swimmer).collect::<Vec<_>>());
    let inp: Option<Inputs<V>> =
        Inputs::gather(&lanes.iter().map(|j| &j.inputs).collect::<Vec<_>>());
    let (Some(sw), Some(inp)) = (sw, inp) else {
        return chunk.iter().map(|j| run_one(j, cfg)).collect();
    };
    advance_pack(
        &Pack {
            sw,
            inp,
            jobs: &lanes,
            real: chunk.len(),
        },
        cfg,
    )
}

/// A pack's instances in lanes, with their jobs (padded to a full pack).
struct Pack<'a, V: Real> {
    sw: Swimmer<V>,
    inp: Inputs<V>,
    jobs: &'a [&'a Job],
    /// How many lanes are real jobs.
    real: usize,
}

/// The stepping loop of [`super::stepper::advance`] with [`super::metrics::Observe`], in
/// lanes: the same steps, windows, samples and tracking as [`run_one`], the window sums in
/// lanes too (each lane's own window, by mask).
#[inline(always)]
fn advance_pack<V: Real>(p: &Pack<V>, cfg: &BatchConfig) -> Vec<Outcome> {
    let n = V::LANES;
    let steps = cfg.steps();
    let dt = cfg.dt_s;
    let windows: Vec<Windows> = p
        .jobs
        .iter()
        .map(|j| Windows::new(steps, dt, j.inputs.tail.freq_hz))
        .collect();
    // The surge samples' spacing depends on dt alone: one for the pack.
    let sample_every = windows[0].sample_every;
    let window_start = V::from_lanes(|i| windows[i].window_start as f64);
    let prev_start = V::from_lanes(|i| windows[i].prev_start as f64);
    let first_observed = windows.iter().map(|w| w.prev_start).min().unwrap_or(0);
    let mut accs: Vec<Accumulator> = (0..n).map(|_| Accumulator::default()).collect();
    // The window's sums (the first five of `step_terms`) and peaks (the last two), and the sum
    // over the window before it.
    let (mut window, mut prev) = ([V::zero(); 7], V::zero());
    let pivot = p.sw.caudal_fin.pivot_x_m;
    let mut s: [V; STATE_LEN] = std::array::from_fn(|k| V::from_lanes(|i| p.jobs[i].initial[k]));
    let mut alive = vec![true; n];
    let mut finals: Vec<State> = p.jobs.iter().map(|j| j.initial).collect();
    // Each lane's tail phase at the start and its rate, for the f32 lanes' phase below.
    let phase0: Vec<f64> = p.jobs.iter().map(|j| j.initial[PHASE]).collect();
    let omega: Vec<f64> = p.jobs.iter().map(|j| TAU * j.inputs.tail.freq_hz).collect();
    for k in 0..steps {
        let st = p.sw.rk4(&s, &p.inp, cfg.mode, dt);
        let failed = st.gimbal_lock | st.non_finite;
        // The lanes that observe this step: alive before it, and it succeeded.
        let ok = V::Mask::from_fn(|i| alive[i]) & !failed;
        if k >= first_observed {
            let t = step_terms(&s, &st.loads, pivot);
            let kf = V::c(k as f64);
            let in_window = !kf.lt(window_start) & ok;
            let in_prev = !kf.lt(prev_start) & !in_window & ok;
            for (sum, x) in window[..5].iter_mut().zip(&t) {
                *sum += V::select(in_window, *x, V::zero());
            }
            for (peak, x) in window[5..].iter_mut().zip(&t[5..]) {
                *peak = V::select(in_window, peak.max(*x), *peak);
            }
            prev += V::select(in_prev, t[0], V::zero());
        }
        let sample = k.is_multiple_of(sample_every);
        for i in 0..n {
            if !alive[i] {
                continue;
            }
            if failed.lane(i) {
                let why = if st.gimbal_lock.lane(i) {
                    StepError::GimbalLock
                } else {
                    StepError::NonFinite
                };
                accs[i].diverged = Some((k, why));
                alive[i] = false;
                finals[i] = lane_of(&s, i);
                continue;
            }
            if sample {
                accs[i]
                    .u_samples
                    .push(s[crate::model::swimmer::idx::U].lane(i));
            }
            if let Some(r) = p.jobs[i].reference.as_deref()
                && (k + 1).is_multiple_of(r.steps_per_frame)
            {
                accs[i].track(r, k + 1, &lane_of(&st.next, i));
            }
        }
        let mut next = st.next;
        if failed.any() {
            // Freeze the failed lanes at their last good state.
            for (i, a) in alive.iter().enumerate() {
                if !a {
                    for (x, f) in next.iter_mut().zip(&finals[i]) {
                        *x = V::from_lanes(|j| if j == i { *f } else { x.lane(j) });
                    }
                }
            }
            if !alive.iter().any(|&a| a) {
                break;
            }
        }
        s = next;
        if V::EPSILON > 1e-10 {
            // In f32 lanes the tail phase is set from the step count, as the GPU kernel does:
            // integrated, each step's increment would be rounded to a multiple of the phase's
            // ulp (1.5e-5 rad at 30 s of a 1 Hz beat), the same way every step, a drift of
            // 0.06 rad by the end. The f64 lanes integrate it, as the reference does.
            let t = (k + 1) as f64 * dt;
            s[PHASE] = V::from_lanes(|i| {
                let x = phase0[i] + omega[i] * t;
                x - TAU * (x * (1.0 / TAU)).floor()
            });
        }
    }
    (0..p.real)
        .map(|i| {
            let mut acc = std::mem::take(&mut accs[i]);
            // From zero sums and peaks (|α| and the hinge moment's magnitude are ≥ 0), adding
            // the lane's totals once sets them.
            acc.add_window(&lane_of(&window, i));
            acc.sum_u_prev = prev.lane(i);
            Outcome {
                acc,
                windows: windows[i],
                final_state: if alive[i] { lane_of(&s, i) } else { finals[i] },
            }
        })
        .collect()
}
