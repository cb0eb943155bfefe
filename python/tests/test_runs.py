"""Runs: a simulation against the binary's own output, symmetry, the swimmer-run/1 format."""

import subprocess

import numpy as np
import pytest

import caudal

# Fresh water at 20 °C, as the tank's run.toml gives it.
WATER = {"density_kg_m3": 998.2, "kinematic_viscosity_m2_s": 1.004e-6}


def test_simulate_writes_what_caudal_simulate_writes(caudal_bin, tmp_path):
    out = tmp_path / "cli"
    subprocess.run(
        [caudal_bin, "simulate", "--planar", "--duration-s", "4", "--freq-hz", "1.5",
         "--bias-deg", "5", "--out", out],
        check=True, capture_output=True,
    )
    run = caudal.simulate(freq_hz=1.5, bias_deg=5.0, duration_s=4.0, planar=True, name="cli")
    run.write(tmp_path / "py")
    for f in ("run.toml", "kinematics.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (out / f).read_bytes(), f
    disk = caudal.read_run(out)
    for name, col in run.kinematics.items():
        np.testing.assert_array_equal(disk.kinematics[name], col)
    summary = __import__("json").loads((out / "summary.json").read_text())
    assert run.summary["steady_surge_speed_m_s"] == summary["steady_surge_speed_m_s"]


def test_a_turned_start_swims_the_turned_path():
    # The horizontal plane has no preferred direction: starting 30° to port rotates the
    # path by 30° and leaves the body-frame velocities as they were.
    a = caudal.simulate(bias_deg=6.0, duration_s=5.0, planar=True).kinematics
    b = caudal.simulate(bias_deg=6.0, duration_s=5.0, planar=True, heading_deg=30.0).kinematics
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    np.testing.assert_allclose(b["x_m"], c * a["x_m"] - s * a["y_m"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b["y_m"], s * a["x_m"] + c * a["y_m"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b["psi_rad"], a["psi_rad"] + np.radians(30.0), atol=1e-12)
    for body in ("u_m_s", "v_m_s", "r_rad_s", "theta_cf_rad"):
        np.testing.assert_allclose(b[body], a[body], rtol=0, atol=1e-12)
    assert abs(a["psi_rad"][-1]) > 0.05, "the bias turns the swimmer"


def test_from_rest_the_fin_drives_the_swimmer_forward():
    run = caudal.simulate(duration_s=10.0, planar=True)
    k = run.kinematics
    assert k["t_s"][0] == 0.0 and k["u_m_s"][0] == 0.0
    assert k["x_m"][-1] > 0.1 and run.summary["steady_surge_speed_m_s"] > 0.0
    assert len(run) == len(k["t_s"]) == 301


def test_a_run_built_from_arrays_round_trips(tmp_path):
    t = np.arange(50) / 30.0
    beat = np.sin(2 * np.pi * 0.9 * t)
    kin = {"t_s": t, "x_m": 0.1 * t, "y_m": np.zeros_like(t), "psi_rad": 0.01 * beat,
           "theta_tp_rad": 0.3 * beat, "h_tp_m": np.zeros_like(t),
           "theta_cf_rad": 0.2 * beat, "h_cf_m": 0.01 * beat}
    run = caudal.Run({"name": "tank-07", "frame_rate_hz": 30.0, "fluid": WATER}, kin)
    run.write(tmp_path / "tank-07")
    back = caudal.read_run(tmp_path / "tank-07")
    assert back.name == "tank-07" and back.meta["frame_rate_hz"] == 30.0
    for name, col in kin.items():
        np.testing.assert_array_equal(back.kinematics[name], col)
    df = back.to_pandas()
    assert list(df.columns) == list(kin) and len(df) == 50


def test_a_bad_run_file_is_named_with_its_line(tmp_path):
    good = caudal.simulate(duration_s=1.0, planar=True)
    good.write(tmp_path / "r")
    csv = tmp_path / "r" / "kinematics.csv"
    lines = csv.read_text().splitlines()
    lines[3] = "1.0,abc" + lines[3][lines[3].index(",", 4):]
    csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(caudal.CaudalError, match=r"kinematics.csv:4: "):
        caudal.read_run(tmp_path / "r")
    with pytest.raises(caudal.CaudalError, match="frame_rate_hz"):
        caudal.Run({"name": "x", "fluid": WATER}, {"t_s": np.zeros(3)})


def test_a_command_outside_its_range_is_refused():
    with pytest.raises(ValueError, match="freq_hz = 25"):
        caudal.simulate(freq_hz=25.0)


def test_writing_never_replaces_a_folder_caudal_did_not_write(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("a person's file")
    with pytest.raises(caudal.CaudalError):
        caudal.simulate(duration_s=1.0, planar=True).write(mine)
    assert (mine / "notes.txt").read_text() == "a person's file"
