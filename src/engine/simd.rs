//! The CPU batch at SIMD width: instances packed N to a vector ([`Lanes<N>`]), advanced by
//! the same generic step as the scalar reference ([`Swimmer::rk4`]), on a rayon pool over
//! packs.
//!
//! The instruction set is chosen at run time ([`Isa::detect`]): the pack loop is compiled
//! three times, for AVX-512 (8 lanes), AVX2 with FMA (4 lanes, two vectors of them for
//! independent work) and the x86-64 baseline SSE2 (4 lanes as two pairs), and the widest the
//! CPU has runs. A binary built for a generic x86-64 therefore still uses AVX-512 where it is
//! present. Elsewhere the baseline loop runs (what LLVM makes of it for that target).
//!
//! A pack holds N consecutive jobs of one structure (see [`Gather`]); jobs that do not pack
//! (a different set of optional terms, different recorded fins) run on the scalar path, one by
//! one, with the same results. The last pack is padded with copies of its last job, whose
//! results are dropped. A lane that fails (gimbal lock, a non-finite state) is flagged at the
//! step it failed, exactly as the scalar loop flags it, and frozen at its last good state; the
//! other lanes go on.

use super::metrics::{Accumulator, Windows, step_terms};
use super::{BatchConfig, Job, Outcome, run_one};
use crate::model::num::lanes::LaneMask;
use crate::model::num::{Gather, Lanes, Mask, Real, lane_of};
use crate::model::swimmer::{Inputs, STATE_LEN, State, StepError, Swimmer};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The vector instruction set the pack loop runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Isa {
    /// AVX-512F (with DQ and VL): 8 f64 lanes a vector.
    Avx512,
    /// AVX2 with FMA: 4 f64 lanes a vector.
    Avx2,
    /// The target's baseline (SSE2 on x86-64: 2 f64 lanes a vector).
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

    /// Instances a pack holds.
    pub fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            Isa::Avx2 | Isa::Baseline => 4,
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

/// Runs every job with the instruction set [`Isa::detect`] picks; `progress` is called with
/// the number of instances finished so far. The outcomes are in the jobs' order.
pub fn run(jobs: &[Job], cfg: &BatchConfig, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    run_with(Isa::detect(), jobs, cfg, progress)
}

/// [`run`] with a given instruction set (one the CPU has: [`Isa::detect`] or narrower).
pub fn run_with(
    isa: Isa,
    jobs: &[Job],
    cfg: &BatchConfig,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<Outcome> {
    let n = isa.lanes();
    let done = AtomicUsize::new(0);
    let chunks: Vec<&[Job]> = jobs.chunks(n).collect();
    let per: Vec<Vec<Outcome>> = chunks
        .par_iter()
        .map(|chunk| {
            let out = match isa {
                Isa::Avx512 => pack::<8>(chunk, cfg, isa),
                Isa::Avx2 | Isa::Baseline => pack::<4>(chunk, cfg, isa),
            };
            progress(done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len());
            out
        })
        .collect();
    per.into_iter().flatten().collect()
}

/// One pack: gathered into lanes if its jobs share a structure, else one by one.
fn pack<const N: usize>(chunk: &[Job], cfg: &BatchConfig, isa: Isa) -> Vec<Outcome> {
    let lanes: Vec<&Job> = (0..N).map(|i| &chunk[i.min(chunk.len() - 1)]).collect();
    let sw: Option<Swimmer<Lanes<N>>> =
        Swimmer::gather(&lanes.iter().map(|j| &j.swimmer).collect::<Vec<_>>());
    let inp: Option<Inputs<Lanes<N>>> =
        Inputs::gather(&lanes.iter().map(|j| &j.inputs).collect::<Vec<_>>());
    let (Some(sw), Some(inp)) = (sw, inp) else {
        return chunk.iter().map(|j| run_one(j, cfg)).collect();
    };
    let p = Pack {
        sw,
        inp,
        jobs: &lanes,
        real: chunk.len(),
    };
    #[cfg(target_arch = "x86_64")]
    {
        match isa {
            // SAFETY: `Isa::best` found these features on this CPU.
            Isa::Avx512 => return unsafe { pack_avx512(&p, cfg) },
            Isa::Avx2 => return unsafe { pack_avx2(&p, cfg) },
            Isa::Baseline => {}
        }
    }
    let _ = isa;
    advance_pack(&p, cfg)
}

/// A pack's instances in lanes, with their jobs (padded to N).
struct Pack<'a, const N: usize> {
    sw: Swimmer<Lanes<N>>,
    inp: Inputs<Lanes<N>>,
    jobs: &'a [&'a Job],
    /// How many lanes are real jobs.
    real: usize,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
fn pack_avx512<const N: usize>(p: &Pack<N>, cfg: &BatchConfig) -> Vec<Outcome> {
    advance_pack(p, cfg)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn pack_avx2<const N: usize>(p: &Pack<N>, cfg: &BatchConfig) -> Vec<Outcome> {
    advance_pack(p, cfg)
}

/// The stepping loop of [`super::stepper::advance`] with [`super::metrics::Observe`], in
/// lanes: the same steps, windows, samples and tracking as [`run_one`], the window sums in
/// lanes too (each lane's own window, by mask).
#[inline(always)]
fn advance_pack<const N: usize>(p: &Pack<N>, cfg: &BatchConfig) -> Vec<Outcome> {
    let steps = cfg.steps();
    let dt = cfg.dt_s;
    let windows: Vec<Windows> = p
        .jobs
        .iter()
        .map(|j| Windows::new(steps, dt, j.inputs.tail.freq_hz))
        .collect();
    // The surge samples' spacing depends on dt alone: one for the pack.
    let sample_every = windows[0].sample_every;
    let window_start = Lanes::<N>::from_lanes(|i| windows[i].window_start as f64);
    let prev_start = Lanes::<N>::from_lanes(|i| windows[i].prev_start as f64);
    let first_observed = windows.iter().map(|w| w.prev_start).min().unwrap_or(0);
    let mut accs: Vec<Accumulator> = (0..N).map(|_| Accumulator::default()).collect();
    let (mut sums, mut peaks, mut prev) = ([Lanes::<N>::zero(); 5], [Lanes::<N>::zero(); 2], Lanes::<N>::zero());
    let pivot = p.sw.caudal_fin.pivot_x_m;
    let mut s: [Lanes<N>; STATE_LEN] =
        std::array::from_fn(|k| Lanes(std::array::from_fn(|i| p.jobs[i].initial[k])));
    let mut alive = [true; N];
    let mut finals: [State; N] = std::array::from_fn(|i| p.jobs[i].initial);
    for k in 0..steps {
        let st = p.sw.rk4(&s, &p.inp, cfg.mode, dt);
        let failed = st.gimbal_lock | st.non_finite;
        // The lanes that observe this step: alive before it, and it succeeded.
        let ok = LaneMask(alive) & !failed;
        if k >= first_observed {
            let t = step_terms(&s, &st.loads, pivot);
            let kf = Lanes::<N>::c(k as f64);
            let in_window = !kf.lt(window_start) & ok;
            let in_prev = !kf.lt(prev_start) & !in_window & ok;
            for (sum, x) in sums.iter_mut().zip(&t) {
                *sum += Lanes::select(in_window, *x, Lanes::zero());
            }
            for (peak, x) in peaks.iter_mut().zip(&t[5..]) {
                *peak = Lanes::select(in_window, peak.max(*x), *peak);
            }
            prev += Lanes::select(in_prev, t[0], Lanes::zero());
        }
        let sample = k.is_multiple_of(sample_every);
        for i in 0..N {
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
                accs[i].u_samples.push(s[crate::model::swimmer::idx::U].0[i]);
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
                        x.0[i] = *f;
                    }
                }
            }
            if !alive.iter().any(|&a| a) {
                break;
            }
        }
        s = next;
    }
    (0..p.real)
        .map(|i| {
            let mut acc = std::mem::take(&mut accs[i]);
            acc.sum_u = sums[0].0[i];
            acc.sum_speed = sums[1].0[i];
            acc.sum_r = sums[2].0[i];
            acc.sum_thrust_power = sums[3].0[i];
            acc.sum_fin_power = sums[4].0[i];
            acc.max_alpha = peaks[0].0[i];
            acc.max_hinge_moment = peaks[1].0[i];
            acc.sum_u_prev = prev.0[i];
            Outcome {
                acc,
                windows: windows[i],
                final_state: if alive[i] { lane_of(&s, i) } else { finals[i] },
            }
        })
        .collect()
}
