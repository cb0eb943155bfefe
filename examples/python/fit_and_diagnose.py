"""Fit a collection's coefficients, then diagnose what the fitted model still misses.

    python examples/python/fit_and_diagnose.py [COLLECTION] [--out DIR]

With a COLLECTION (a folder of swimmer-run/1 runs, e.g. data/nominal from `caudal truth designs/truth/nominal.toml --out data/nominal`) it fits
and calibrates on that. Without one it makes a stand-in: four runs of a swimmer whose drags
and fin differ from the built-in design, swum by the model with a tracking rig's noise added.
The fit's estimates and held-out errors are printed; the diagnosis (a calibration, in-sample
on these runs) is written to DIR as `caudal diagnose` writes it.
"""

import argparse
import pathlib
import tempfile

import numpy as np

import caudal

TANK = {"drag.axial_scale": 1.3, "drag.lateral_scale": 1.5, "caudal_fin.lift_slope_scale": 0.85}
NOISE = {"x_m": 3.6e-4, "y_m": 3.6e-4, "psi_rad": 8e-3, "theta_tp_rad": 1.3e-2,
         "h_tp_m": 3.6e-4, "theta_cf_rad": 1.7e-2, "h_cf_m": 3.6e-4}


def stand_in(folder: pathlib.Path) -> pathlib.Path:
    """Four noisy runs of a swimmer unlike the built-in design (straight and turning)."""
    tank = caudal.Design.builtin().replace(**TANK)
    rng = np.random.default_rng(7)
    for k, (freq, bias) in enumerate([(0.85, 0.0), (0.95, 6.0), (1.05, -4.0), (0.9, 3.0)]):
        name = f"run-{k + 1:02}"
        sim = caudal.simulate(tank, freq_hz=freq, bias_deg=bias, duration_s=12.0, planar=True)
        # As a tank records it: positions and angles with noise, no velocities; run.toml
        # keeps the marker stations (the fin's heave is read at marker 7).
        recorded = {c: v + NOISE.get(c, 0.0) * rng.standard_normal(len(v))
                    for c, v in sim.kinematics.items() if c not in ("u_m_s", "v_m_s", "r_rad_s")}
        meta = dict(sim.meta, name=name, notes={"text": "the example's stand-in tank run"})
        caudal.Run(meta, recorded).write(folder / name)
    return folder


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("collection", nargs="?")
    p.add_argument("--out", default="diagnosis")
    p.add_argument("--backend", default="auto")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as scratch:
        collection = (pathlib.Path(args.collection) if args.collection
                      else stand_in(pathlib.Path(scratch)))
        fit = caudal.fit(collection, backend=args.backend)
        print(f"fitted on {fit.train_runs}, held out {fit.heldout_runs}")
        for name in fit.names:
            truth = "" if args.collection else f"  (made with {TANK.get(name, 1.0)})"
            print(f"  {name:30} {fit.coefficients[name]:8.4f} ± {fit.std[name]:.4f}{truth}")
        for stage in ("nominal", "output_error"):
            e = fit.heldout_nrmse[stage]
            print(f"  held-out NRMSE {stage:13} u {e['u']:.3f}  v {e['v']:.3f}  r {e['r']:.3f}")

        d = caudal.diagnose(collection, fit.fitted_design, backend=args.backend,
                            progress=lambda stage: print(f"  diagnose: {stage}"))
        d.write(args.out)
        print(f"verdict: {d.verdict} {d.effects}: {d.words}")
        x = d.gap_map[d.gap_map_axes["channel"].index("X"), :, :, 0]
        print(f"  held-out surge residual energy a row, by support and phase:\n{np.round(x, 2)}")
        print(f"  wrote {args.out}/ (report.html, diagnosis.json, calibrated.toml, ...)")


if __name__ == "__main__":
    main()
