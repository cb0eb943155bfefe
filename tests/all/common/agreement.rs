//! What the GPU and SIMD agreement tests share: randomised designs and the comparison of two
//! runners' outcomes against the tolerances derived in `tests/all/gpu_agreement.rs`.

use super::Rng;
use caudal::design::Design;
use caudal::engine::simulate::{rest_state, summary_of};
use caudal::engine::{Job, Outcome};
use caudal::model::swimmer::{Mode, idx};

/// `n` random designs and tail gains from `seed`, optionally with every effect of the catalog
/// at random coefficients.
pub fn random_jobs(n: usize, seed: u64, effects: bool) -> Vec<Job> {
    let base = Design::mcmastercarp();
    let span = base.caudal_planform().span_m;
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|i| {
            let mut d = base.clone();
            let f = &mut d.caudal_fin.fin;
            f.aspect_ratio = rng.range(3.0, 10.0);
            f.sweep_le_deg = rng.range(0.0, 50.0);
            f.taper = rng.range(0.1, 0.8);
            f.span_m = Some(span * rng.range(0.6, 1.4));
            d.tail.freq_hz = rng.range(0.4, 2.0);
            d.tail.amp_deg = rng.range(5.0, 30.0);
            d.tail.bias_deg = rng.range(-10.0, 10.0);
            d.tail.pitch_heave_ratio = rng.range(1.0, 3.0);
            d.tail.pitch_phase_deg = rng.range(60.0, 120.0);
            if let Some(p) = &mut d.pectoral_fins {
                p.collective_deg = rng.range(-3.0, 3.0);
            }
            if effects {
                // Every effect of the catalog at random coefficients (their own stream).
                let mut r = Rng::new(seed ^ (0xeffec7 + i as u64));
                super::set_every_effect(&mut d, &mut r, true);
            }
            d.validate(std::path::Path::new("random")).unwrap();
            Job::new(d.swimmer(), d.default_inputs(), rest_state())
        })
        .collect()
}

/// The worst error over tolerance of `b` against the reference `a`, per check (mean surge
/// speed, mean speed, fin power, peak servo torque, efficiency, final velocities, final pose),
/// with where it was; panics if the two disagree on which instances diverged.
pub fn worst_disagreement(
    jobs: &[Job],
    c: &[Outcome],
    g: &[Outcome],
    mode: Mode,
    dt_s: f64,
) -> ([f64; 7], [String; 7]) {
    let mut worst = [0.0f64; 7];
    let mut worst_at: [String; 7] = Default::default();
    for (k, ((job, a), b)) in jobs.iter().zip(c).zip(g).enumerate() {
        assert_eq!(
            a.acc.diverged.is_some(),
            b.acc.diverged.is_some(),
            "instance {k}: divergence differs"
        );
        if a.acc.diverged.is_some() {
            continue;
        }
        let sa = summary_of(
            "a",
            &job.swimmer,
            &job.inputs,
            mode,
            &a.acc,
            &a.windows,
            dt_s,
        );
        let sb = summary_of(
            "b",
            &job.swimmer,
            &job.inputs,
            mode,
            &b.acc,
            &b.windows,
            dt_s,
        );
        let u = sa.steady_surge_speed_m_s;
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-12);
        let checks = [
            (rel(sb.steady_surge_speed_m_s, u), 1e-3, "mean surge speed"),
            (
                rel(sb.mean_speed_m_s, sa.mean_speed_m_s),
                1e-3,
                "mean speed",
            ),
            (rel(sb.fin_power_w, sa.fin_power_w), 2e-3, "fin power"),
            (
                rel(sb.servo_torque_n_m, sa.servo_torque_n_m),
                2e-3,
                "peak servo torque",
            ),
            // 2e-3 relative, with a floor of 1e-5: a design whose fin hardly does work has an
            // efficiency that is the ratio of two powers near zero (measured: 0.0026 from a fin
            // power of -7e-5 W), where f32 rounding of either moves the ratio by far more than
            // 2e-3 of itself; 1e-5 is a thousandth of any efficiency a swimming design reaches.
            (
                (sb.propulsive_efficiency - sa.propulsive_efficiency).abs()
                    / (2e-3 * sa.propulsive_efficiency.abs() + 1e-5),
                1.0,
                "efficiency",
            ),
            (
                [idx::U, idx::V, idx::W, idx::P, idx::Q, idx::R]
                    .iter()
                    .map(|&i| (a.final_state[i] - b.final_state[i]).abs() / (2e-3 * u.abs() + 1e-5))
                    .fold(0.0, f64::max),
                1.0,
                "final velocities",
            ),
            (
                [idx::X, idx::Y, idx::Z]
                    .iter()
                    .map(|&i| {
                        (a.final_state[i] - b.final_state[i]).abs()
                            / (2e-3 + 1e-3 * a.final_state[i].abs())
                    })
                    .chain(
                        [idx::PHI, idx::THETA, idx::PSI]
                            .iter()
                            .map(|&i| (a.final_state[i] - b.final_state[i]).abs() / 2e-3),
                    )
                    .fold(0.0, f64::max),
                1.0,
                "final pose",
            ),
        ];
        for (j, (err, tol, what)) in checks.iter().enumerate() {
            if err / tol > worst[j] {
                worst[j] = err / tol;
                worst_at[j] =
                    format!("instance {k}: {what} differs by {err:.3e} (tolerance {tol:.1e})");
            }
        }
    }
    (worst, worst_at)
}

/// Asserts that `b` agrees with the reference `a` on every check of [`worst_disagreement`],
/// printing the worst error over tolerance per check (`label` names the comparison).
pub fn assert_agree(
    jobs: &[Job],
    a: &[Outcome],
    b: &[Outcome],
    mode: Mode,
    dt_s: f64,
    label: &str,
) {
    let (worst, at) = worst_disagreement(jobs, a, b, mode, dt_s);
    eprintln!("{label} {mode:?}: worst error / tolerance per check: {worst:?}");
    for (w, at) in worst.iter().zip(&at) {
        assert!(*w <= 1.0, "{label} {mode:?}: {at}");
    }
}
