//! What one RK4 step costs in floating-point work, and what a core can do: the two halves of
//! the roofline `caudal bench --roofline` reports.
//!
//! The counts come from running the generic step once with [`Counted`] numbers, so they are
//! the code's own (every add, multiply, divide, square root and transcendental call the step
//! makes), not a hand count. The peak is measured: independent chains of fused multiply-adds
//! in vector lanes, compiled for the instruction set [`Isa::detect`] picks, for long enough to
//! time. Rust never fuses a·b + c on its own, so the step's arithmetic can reach at most half
//! of that peak.

use super::simd::Isa;
use crate::model::num::{Counted, Gather, count::OpCounts};
use crate::model::swimmer::{Inputs, Mode, Swimmer};

/// The operations of one RK4 step of `sw` under `inp` in a swimming state: forward at
/// 0.05 m/s with some sway and yaw, a quarter beat in, and in 6-DOF some heave, roll, pitch and
/// their rates (so the pectoral fins meet the flow at an angle; in planar mode they meet it
/// level, and their flow angle's atan2 is skipped).
pub fn step_counts(sw: &Swimmer, inp: &Inputs, mode: Mode, dt: f64) -> OpCounts {
    use crate::model::swimmer::{STATE_LEN, idx};
    let c: Swimmer<Counted> = Swimmer::gather(&[sw]).expect("one swimmer always packs");
    let ci: Inputs<Counted> = Inputs::gather(&[inp]).expect("one input always packs");
    let mut s = [Counted(0.0); STATE_LEN];
    s[idx::PHASE] = Counted(std::f64::consts::FRAC_PI_2);
    s[idx::U] = Counted(0.05);
    s[idx::V] = Counted(0.005);
    s[idx::R] = Counted(0.02);
    if mode == Mode::SixDof {
        for (k, x) in [
            (idx::PHI, 0.02),
            (idx::THETA, 0.03),
            (idx::W, 0.002),
            (idx::P, 0.01),
            (idx::Q, -0.01),
        ] {
            s[k] = Counted(x);
        }
    }
    OpCounts::of(|| c.rk4(&s, &ci, mode, dt)).0
}

/// A core's measured peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// FLOP/s, two FLOPs a multiply-add.
    pub flops: f64,
    /// f64 lanes per instruction in the chains timed.
    pub lanes: u64,
    /// Whether the chains were fused multiply-adds (one instruction each) rather than a
    /// multiply and an add.
    pub fused: bool,
}

impl Peak {
    /// The ceiling of code whose multiplies and adds are separate instructions, as the step's
    /// are (Rust never contracts a·b + c): half a fused peak, the whole of an unfused one.
    pub fn unfused(&self) -> f64 {
        if self.fused {
            self.flops / 2.0
        } else {
            self.flops
        }
    }
}

/// The peak of one core at the width of `isa`: fused multiply-adds where the instruction set
/// has them (AVX-512, AVX2 with FMA; aarch64's `fmadd`), else a multiply and an add (an x86-64
/// core with SSE2 alone).
pub fn peak_flops(isa: Isa) -> Peak {
    let iters = 20_000_000u64;
    let started = std::time::Instant::now();
    let sink = match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::detect` found AVX-512F and FMA on this CPU.
        Isa::Avx512 => unsafe { fma_avx512(iters) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::detect` found AVX2 and FMA on this CPU.
        Isa::Avx2 => unsafe { fma_avx2(iters) },
        #[cfg(target_arch = "x86_64")]
        _ => mul_add_sse2(iters),
        #[cfg(not(target_arch = "x86_64"))]
        _ => fma_chains::<2>(iters),
    };
    let wall = started.elapsed().as_secs_f64();
    std::hint::black_box(sink);
    let lanes = match isa {
        Isa::Avx512 => 8,
        Isa::Avx2 => 4,
        Isa::Baseline => 2,
    };
    Peak {
        flops: (iters * CHAINS as u64 * lanes * 2) as f64 / wall,
        lanes,
        fused: !(cfg!(target_arch = "x86_64") && isa == Isa::Baseline),
    }
}

/// The summed peak of `threads` cores at once (each running [`peak_flops`]'s loop, started
/// together): the ceiling a batch's thread scaling is judged against, since cores that share
/// vector units, power or memory bandwidth cannot scale past it.
pub fn peak_flops_threads(isa: Isa, threads: usize) -> f64 {
    let threads = threads.max(1);
    let barrier = std::sync::Barrier::new(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    barrier.wait();
                    peak_flops(isa).flops
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or(0.0)).sum()
    })
}

/// Independent accumulators: enough to cover an FMA's latency (4 cycles) on two ports.
const CHAINS: usize = 12;

/// The portable chains, for an architecture other than x86-64. `f64::mul_add` is one
/// instruction where the target has a hardware FMA (aarch64's `fmadd` always), and a libm call
/// where it has none, so there this reads far below the core's peak.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn fma_chains<const N: usize>(iters: u64) -> f64 {
    let x = std::hint::black_box(0.999_999_9);
    let y = std::hint::black_box(1e-7);
    let mut acc = [[1.0f64; N]; CHAINS];
    for _ in 0..iters {
        for a in acc.iter_mut() {
            for l in a.iter_mut() {
                *l = l.mul_add(x, y);
            }
        }
    }
    acc.iter().flatten().sum()
}

// The x86 chains are written with the registers' own FMA instructions. Left to LLVM, the
// array of chains above was vectorised for AVX-512 but not for AVX2: there it compiled to 48
// scalar `vfmadd213sd` with accumulators spilled to the stack, and "measured" a peak of 5.1e9
// FLOP/s on an AMD EPYC AVX2 core whose SIMD step ran at 155 % of it.

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn fma_avx512(iters: u64) -> f64 {
    use std::arch::x86_64::*;
    let x = _mm512_set1_pd(std::hint::black_box(0.999_999_9));
    let y = _mm512_set1_pd(std::hint::black_box(1e-7));
    let mut acc = [_mm512_set1_pd(1.0); CHAINS];
    for _ in 0..iters {
        for a in acc.iter_mut() {
            *a = _mm512_fmadd_pd(*a, x, y);
        }
    }
    acc.iter().map(|&a| _mm512_reduce_add_pd(a)).sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_avx2(iters: u64) -> f64 {
    use std::arch::x86_64::*;
    let x = _mm256_set1_pd(std::hint::black_box(0.999_999_9));
    let y = _mm256_set1_pd(std::hint::black_box(1e-7));
    let mut acc = [_mm256_set1_pd(1.0); CHAINS];
    for _ in 0..iters {
        for a in acc.iter_mut() {
            *a = _mm256_fmadd_pd(*a, x, y);
        }
    }
    acc.iter()
        .map(|&a| {
            let pair = _mm_add_pd(_mm256_castpd256_pd128(a), _mm256_extractf128_pd::<1>(a));
            _mm_cvtsd_f64(_mm_add_sd(pair, _mm_unpackhi_pd(pair, pair)))
        })
        .sum()
}

/// An x86-64 core without AVX2 and FMA (the baseline, SSE2): a multiply and an add per lane,
/// two lanes, no fused instruction to time. `f64::mul_add` there is libm's software `fma`, a
/// call per operation, which read a small fraction of the core's peak.
#[cfg(target_arch = "x86_64")]
fn mul_add_sse2(iters: u64) -> f64 {
    use std::arch::x86_64::*;
    // SAFETY (of every intrinsic below): SSE2 is part of x86-64 itself.
    unsafe {
        let x = _mm_set1_pd(std::hint::black_box(0.999_999_9));
        let y = _mm_set1_pd(std::hint::black_box(1e-7));
        let mut acc = [_mm_set1_pd(1.0); CHAINS];
        for _ in 0..iters {
            for a in acc.iter_mut() {
                *a = _mm_add_pd(_mm_mul_pd(*a, x), y);
            }
        }
        acc.iter()
            .map(|&a| _mm_cvtsd_f64(_mm_add_sd(a, _mm_unpackhi_pd(a, a))))
            .sum()
    }
}
