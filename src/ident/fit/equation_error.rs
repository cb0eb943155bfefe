//! The equation-error stage: the planar equations of motion at every measured frame, affine in
//! the free coefficients, as a bounded least squares solved by Clarabel.
//!
//! ## What it is good for, measured
//!
//! It is the output error's starting point, not an estimate to report. On the synthetic runs of
//! `tests/all/fit.rs` at the recorded noise level (truth axial drag 1.4, lateral drag 1.6, sway
//! added mass 0.8, lift slope 0.8) it gives 1.32, 0.45, 0.0 and 0.73: within 15 % for the axial
//! drag and the lift slope, not for the two sway coefficients. Removing the noise channel by
//! channel puts the bias on the 0.36 mm position noise (without it: 1.34, 1.54, 0.78, 0.78),
//! which the Savitzky-Golay derivatives turn into sway-acceleration noise of about the
//! signal's size. Instrumental variables (the same regressors on windowed replays of the
//! training runs, two iterations of Young's bootstrap IV, solved as the same bounded QP) do not
//! remove it, even with instruments replayed from the true coefficients (lateral drag 0.6-1.3,
//! sway added mass −0.08): the bias is not only the regressors' noise (the cross-flow drag
//! w·|w| of small local cross-flows w is nonlinear in that noise, and an error in a window's
//! recorded initial sway persists through the window), so this stage uses none. The output
//! error from this start recovers all four within 7 %.

use super::{Coefficient, FitError, Problem};
use crate::design::Design;
use crate::ident::replay::{self, Drive, Recording};
use crate::model::swimmer::{Mode, idx};
use serde::Serialize;
use std::collections::BTreeMap;

/// The equation errors (surge, sway, yaw rows) at every usable frame of the recordings.
#[allow(
    clippy::needless_range_loop,
    reason = "k indexes several per-frame series at once"
)]
fn equation_errors(design: &Design, recs: &[Recording], drive: Drive) -> Vec<[f64; 3]> {
    let sw = design.swimmer();
    let m = sw.apparent_mass();
    let rows = [0usize, 1, 5];
    let mut out = Vec::new();
    for rec in recs {
        let Ok((swr, inputs)) =
            replay::prepare_held(&sw, rec, drive, replay::FinStations::of(design))
        else {
            continue;
        };
        let margin = 6;
        for k in margin..rec.len().saturating_sub(margin) {
            if rec.filled[k] {
                continue;
            }
            let mut s = [0.0; crate::model::swimmer::STATE_LEN];
            s[idx::U] = rec.vel[0][k];
            s[idx::V] = rec.vel[1][k];
            s[idx::R] = rec.vel[2][k];
            s[idx::PSI] = rec.pose[2][k];
            s[idx::PHASE] = rec.t[k];
            if swr.caudal_fin.unsteady.is_some() {
                // Under unsteady_lift the lag state is not measured: the equation error takes
                // its steady value at the quasi-steady angle (the output error then replays
                // the lag).
                let m = swr.transmission.motion(&inputs[k].tail, s[idx::PHASE]);
                s[idx::LAG] = crate::model::caudal_fin::Unsteady::steady(
                    swr.caudal_fin
                        .load(s[idx::U], s[idx::V], s[idx::R], &m)
                        .alpha,
                );
            }
            let loads = swr.loads(
                &s,
                &inputs[k],
                Mode::Planar,
                &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            );
            let acc = [rec.acc[0][k], 0.0, 0.0, 0.0, 0.0, 0.0];
            let mut nud = acc;
            nud[1] = rec.acc[1][k];
            nud[5] = rec.acc[2][k];
            let mut e = [0.0; 3];
            for (i, &r) in rows.iter().enumerate() {
                let mnu: f64 = (0..6).map(|j| m[r][j] * nud[j]).sum();
                e[i] = mnu - loads.total[r];
            }
            out.push(e);
        }
    }
    out
}

/// One coefficient's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Value (the starting value when not identifiable).
    pub value: f64,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Standard deviation from the equation-error covariance.
    pub std: f64,
    /// Whether the data pin it down.
    pub identifiable: bool,
    /// Whether the estimate sits on a bound.
    pub at_bound: bool,
    /// Variance inflation factor of its regressor.
    pub vif: f64,
    /// Why it is flagged, if it is.
    pub note: Option<String>,
}

/// The equation-error stage's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QpResult {
    /// Clarabel's status of the last solve.
    pub status: String,
    /// Per coefficient.
    pub free: BTreeMap<String, Estimate>,
    /// The values, in the problem's order (unidentifiable ones at their start).
    #[serde(skip)]
    pub theta: Vec<f64>,
    /// RMS weighted residual before and after.
    pub residual_rms: [f64; 2],
    /// Equations used.
    pub equations: usize,
}

pub(super) fn solve_bounded_ls(
    jw: &nalgebra::DMatrix<f64>,
    bw: &nalgebra::DVector<f64>,
    free: &[Coefficient],
) -> Result<(Vec<f64>, String), FitError> {
    let lower: Vec<f64> = free.iter().map(|c| c.lower).collect();
    let upper: Vec<f64> = free.iter().map(|c| c.upper).collect();
    bounded_qp(jw, bw, &vec![0.0; free.len()], &lower, &upper)
}

/// `minimise ‖J·θ − b‖² + lᵀθ  subject to  lower ≤ θ ≤ upper`, a Clarabel QP: the bounded
/// least squares of both fit stages and, with a linear term l ≥ 0 on non-negative variables,
/// the L1-penalised (lasso) selection of `caudal diagnose`. The solution and the status.
pub fn bounded_qp(
    jw: &nalgebra::DMatrix<f64>,
    bw: &nalgebra::DVector<f64>,
    linear: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> Result<(Vec<f64>, String), FitError> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    };
    let p = lower.len();
    let jtj = jw.transpose() * jw;
    let jtb = jw.transpose() * bw;
    let dense: Vec<Vec<f64>> = (0..p)
        .map(|i| (0..p).map(|j| 2.0 * jtj[(i, j)]).collect())
        .collect();
    let pm = CscMatrix::from(&dense).to_triu();
    let q: Vec<f64> = (0..p).map(|i| -2.0 * jtb[i] + linear[i]).collect();
    // θ ≤ upper and −θ ≤ −lower.
    let mut a = vec![vec![0.0; p]; 2 * p];
    let mut b = vec![0.0; 2 * p];
    for i in 0..p {
        a[i][i] = 1.0;
        b[i] = upper[i];
        a[p + i][i] = -1.0;
        b[p + i] = -lower[i];
    }
    let am = CscMatrix::from(&a);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| FitError::Solver(e.to_string()))?;
    let mut solver = DefaultSolver::new(&pm, &q, &am, &b, &[NonnegativeConeT(2 * p)], settings)
        .map_err(|e| FitError::Solver(format!("{e:?}")))?;
    solver.solve();
    let status = solver.solution.status;
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved | SolverStatus::MaxIterations => {}
        other => return Err(FitError::Solver(format!("status {other:?}"))),
    }
    Ok((solver.solution.x.clone(), format!("{status:?}")))
}

/// The equation-error stage.
pub fn equation_error(pb: &Problem) -> Result<QpResult, FitError> {
    let p = pb.free.len();
    let mut theta = pb.start();
    let e0 = equation_errors(&pb.design_with(&theta), pb.train, pb.drive);
    let n = e0.len();
    if n < 10 * p {
        return Err(FitError::Settings(format!(
            "{n} usable frames in the training runs for {p} coefficients: need at least {}",
            10 * p
        )));
    }
    // Each equation weighted by its mean square at the start; a channel left out of the fit
    // (`Problem::channels`) by 0.
    let w: [f64; 3] = std::array::from_fn(|r| {
        let ms = e0.iter().map(|e| e[r] * e[r]).sum::<f64>() / n as f64;
        if pb.channels[r] {
            1.0 / ms.max(1e-30)
        } else {
            0.0
        }
    });
    let weighted = |e: &[[f64; 3]]| -> nalgebra::DVector<f64> {
        nalgebra::DVector::from_fn(3 * e.len(), |i, _| e[i / 3][i % 3] * w[i % 3].sqrt())
    };
    // Over the equations of the channels fitted (the others' rows are zero).
    let used = pb.channels.iter().filter(|&&c| c).count();
    let rms = |v: &nalgebra::DVector<f64>| (v.norm_squared() / (used * n).max(1) as f64).sqrt();
    let r_before = rms(&weighted(&e0));
    let mut status = String::new();
    let mut jw = nalgebra::DMatrix::zeros(3 * n, p);
    for _ in 0..3 {
        let base = pb.design_with(&theta);
        let ew = weighted(&equation_errors(&base, pb.train, pb.drive));
        for j in 0..p {
            let c = pb.free[j];
            let h = 1e-3 * (c.upper - c.lower).clamp(1e-6, 1.0);
            let mut t2 = theta.clone();
            let dir = if t2[j] + h <= c.upper { 1.0 } else { -1.0 };
            t2[j] += dir * h;
            let e2 = weighted(&equation_errors(&pb.design_with(&t2), pb.train, pb.drive));
            for i in 0..3 * n {
                jw[(i, j)] = (e2[i] - ew[i]) / (dir * h);
            }
        }
        // e(θ) ≈ e(θ0) + J(θ − θ0) → minimise ‖Jθ − (Jθ0 − e0)‖².
        let b = &jw * nalgebra::DVector::from_vec(theta.clone()) - &ew;
        let (x, s) = solve_bounded_ls(&jw, &b, &pb.free)?;
        status = s;
        theta = x
            .iter()
            .zip(&pb.free)
            .map(|(v, c)| v.clamp(c.lower, c.upper))
            .collect();
    }
    let final_e = weighted(&equation_errors(
        &pb.design_with(&theta),
        pb.train,
        pb.drive,
    ));
    let r_after = rms(&final_e);
    // Uncertainty and identifiability.
    let jtj = jw.transpose() * &jw;
    let dof = (used * n).saturating_sub(p).max(1) as f64;
    let sigma2 = final_e.norm_squared() / dof;
    let cov = jtj
        .clone()
        .try_inverse()
        .unwrap_or_else(|| nalgebra::DMatrix::from_element(p, p, f64::INFINITY));
    let mut free = BTreeMap::new();
    let start = pb.start();
    for j in 0..p {
        let c = pb.free[j];
        let std = (sigma2 * cov[(j, j)]).abs().sqrt();
        // VIF from the regressor's R² on the others: (JᵀJ)⁻¹_jj · (JᵀJ)_jj for centred-free
        // columns is 1/(1 − R²) when the columns are scaled alike.
        let vif = cov[(j, j)] * jtj[(j, j)];
        let at_bound = (theta[j] - c.lower).abs() < 1e-6 * (1.0 + c.lower.abs())
            || (c.upper - theta[j]).abs() < 1e-6 * (1.0 + c.upper.abs());
        // Relative to the value, or to a tenth of the range for a value near zero.
        let rel = std / theta[j].abs().max(0.1 * (c.upper - c.lower).min(1.0));
        let identifiable = vif.is_finite() && vif < 30.0 && (rel < 0.5 || at_bound);
        let note = if !identifiable {
            let partner = (0..p)
                .filter(|&k| k != j)
                .max_by(|&a, &b| {
                    let ca = (cov[(j, a)] / (cov[(j, j)] * cov[(a, a)]).sqrt()).abs();
                    let cb = (cov[(j, b)] / (cov[(j, j)] * cov[(b, b)]).sqrt()).abs();
                    ca.total_cmp(&cb)
                })
                .map(|k| pb.free[k].name);
            Some(format!(
                "not identifiable from these runs (VIF {vif:.0}, relative std {:.0} %{}); kept at its starting value {}",
                100.0 * rel,
                partner.map_or(String::new(), |k| format!(", most collinear with {k}")),
                start[j]
            ))
        } else if at_bound {
            Some("at its bound: the data push it beyond the physical range".into())
        } else {
            None
        };
        free.insert(
            c.name.to_string(),
            Estimate {
                value: if identifiable { theta[j] } else { start[j] },
                lower: c.lower,
                upper: c.upper,
                std,
                identifiable,
                at_bound,
                vif,
                note,
            },
        );
    }
    let theta_out: Vec<f64> = pb.free.iter().map(|c| free[c.name].value).collect();
    Ok(QpResult {
        status,
        free,
        theta: theta_out,
        residual_rms: [r_before, r_after],
        equations: 3 * n,
    })
}
