"""Fits: known coefficients recovered from runs the model made, bad collections refused."""

import numpy as np
import pytest

import caudal

TRUTH = {
    "drag.axial_scale": 1.4,
    "drag.lateral_scale": 1.6,
    "added_mass.scale.sway": 0.8,
    "caudal_fin.lift_slope_scale": 0.8,
}


@pytest.fixture(scope="module")
def collection(tmp_path_factory):
    d = tmp_path_factory.mktemp("collection")
    truth = caudal.Design.builtin().replace(**TRUTH)
    for k, (bias, freq) in enumerate([(0.0, 0.85), (8.0, 0.95), (4.0, 1.05), (-6.0, 0.9)]):
        name = f"run-{k + 1:02}"
        caudal.simulate(truth, freq_hz=freq, bias_deg=bias, duration_s=12.0, planar=True,
                        name=name).write(d / name)
    return d


def test_fit_recovers_the_coefficients_the_runs_were_made_with(collection):
    report = caudal.fit(collection, backend="cpu")
    assert report.train_runs == ["run-01", "run-02", "run-03"]
    assert report.heldout_runs == ["run-04"]
    want = dict(TRUTH, **{"added_mass.scale.yaw": 1.0})
    assert set(report.coefficients) == set(want)
    for name, value in want.items():
        assert report.coefficients[name] == pytest.approx(value, rel=0.03), name
        lo, hi = report.bounds[name]
        assert lo <= report.coefficients[name] <= hi
        assert report.std[name] > 0
    c = report.correlations
    assert c.shape == (5, 5)
    np.testing.assert_allclose(np.diag(c), 1.0, atol=1e-9)
    np.testing.assert_allclose(c, c.T, atol=1e-12)
    # The fit predicts the held-out run it was not fitted on far better than the start.
    ho = report.heldout_nrmse
    for ch in ("u", "v", "r"):
        assert ho["output_error"][ch] < 0.1 * ho["nominal"][ch], ch
    assert report.fitted_design["drag.axial_scale"] == report.coefficients["drag.axial_scale"]
    assert '"schema": "caudal-fit/1"' in report.to_json()


def test_a_missing_collection_or_run_is_named(collection, tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        caudal.fit(tmp_path / "nowhere")
    with pytest.raises(caudal.CaudalError, match="run-09"):
        caudal.fit(collection, test=["run-09"], backend="cpu")
    # An unknown coefficient is a KeyError naming the nearest one, as an unknown design key is.
    with pytest.raises(KeyError, match="did you mean `drag.axial_scale`"):
        caudal.fit(collection, free=["drag.axial_scal"], backend="cpu")
