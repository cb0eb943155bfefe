"""Diagnoses: calibrated on effect-free runs the model made (with the rig's noise), more
effect-free runs raise no alarm; the output directory is the command's."""

import json

import numpy as np
import pytest

import caudal

# The rig's noise on each recorded channel (the tests' fixture in tests/all/common).
NOISE = {"x_m": 3.6e-4, "y_m": 3.6e-4, "psi_rad": 8e-3, "theta_tp_rad": 1.3e-2,
         "h_tp_m": 3.6e-4, "theta_cf_rad": 1.7e-2, "h_cf_m": 3.6e-4}
RECORDED = ["t_s", *NOISE, "cmd_freq_hz", "cmd_amp_rad", "cmd_bias_rad"]


def _collection(path, commands, seed):
    rng = np.random.default_rng(seed)
    for k, (freq, bias) in enumerate(commands):
        name = f"run-{k + 1:02}"
        sim = caudal.simulate(freq_hz=freq, bias_deg=bias, duration_s=12.0, planar=True)
        kin = sim.kinematics
        noisy = {c: kin[c] + NOISE.get(c, 0.0) * rng.standard_normal(len(kin[c]))
                 for c in RECORDED}
        # run.toml as the simulation wrote it (its marker stations), under the run's name.
        caudal.Run(dict(sim.meta, name=name), noisy).write(path / name)
    return path


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    nominal = _collection(tmp_path_factory.mktemp("nominal"),
                          [(0.85, 0.0), (0.95, 6.0), (1.05, -4.0)], seed=11)
    return caudal.diagnose(nominal, backend="cpu", max_iter=20)


def test_a_calibration_is_in_sample_and_carries_its_discrepancy(calibration, tmp_path):
    assert calibration.in_sample
    assert calibration.verdict in ("none", "effects", "parametric_only", "unexplained")
    assert "in-sample" in calibration.words
    calibration.write(tmp_path / "CAL")
    for f in ("diagnosis.json", "report.html", "gap_map.png", "calibrated.toml",
              "discrepancy.json"):
        assert (tmp_path / "CAL" / f).is_file(), f
    on_disk = json.loads((tmp_path / "CAL" / "diagnosis.json").read_text())
    assert on_disk["verdict"] == calibration.report["verdict"]
    assert "[calibration]" in calibration.calibrated_design.to_toml()


def test_effect_free_runs_raise_no_alarm_from_memory_or_from_disk(calibration, tmp_path):
    new = _collection(tmp_path / "new", [(0.9, 3.0), (1.0, -6.0), (0.9, 0.0)], seed=12)
    d = caudal.diagnose(new, calibration.calibrated_design, seed=2)
    assert not d.in_sample
    assert d.verdict == "none", d.words
    assert d.effects == []
    assert d.cautions == [], d.cautions
    calibration.write(tmp_path / "CAL")
    from_disk = caudal.diagnose(new, tmp_path / "CAL" / "calibrated.toml", seed=2)
    assert from_disk.report["groups"] == d.report["groups"]
    # The gap map: one cell per force row, support and phase; energies are non-negative.
    g = d.gap_map
    assert g.shape[0] == 3 and g.shape[3] == 2
    assert d.gap_map_axes["channel"] == ["X", "Y", "N"]
    assert np.all(g[np.isfinite(g)] >= 0)
    names = {c["name"] for c in d.candidates}
    assert "tether" in names and all("null_p99" in c for c in d.candidates)


def test_a_run_not_in_the_collection_is_named(tmp_path):
    new = _collection(tmp_path / "c", [(0.9, 0.0), (1.0, 3.0)], seed=3)
    with pytest.raises(caudal.CaudalError, match="run-07"):
        caudal.diagnose(new, test=["run-07"])
