"""Batches and sweeps: the same numbers as `caudal sweep`, progress, the interpreter released."""

import csv
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import caudal

SWEEP = """format = "caudal-sweep/1"
name = "py-1000"
design = "builtin:mcmastercarp"
mode = "planar"
duration_s = 4.0
dt_s = 0.002
hold = "span"

[[axis]]
key = "caudal_fin.aspect_ratio"
from = 2.0
to = 12.0
steps = 40

[[axis]]
key = "caudal_fin.sweep_le_deg"
from = 0.0
to = 60.0
steps = 25
"""

AXES = ("caudal_fin.aspect_ratio", "caudal_fin.sweep_le_deg")


def _results_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    num = lambda s: float(s) if s != "" else np.nan  # noqa: E731
    return rows, num


@pytest.fixture(scope="module")
def cli_results(caudal_bin, tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "py-1000.toml").write_text(SWEEP)
    subprocess.run(
        [caudal_bin, "sweep", d / "py-1000.toml", "--backend", "cpu", "--out", d / "out"],
        check=True, capture_output=True,
    )
    return _results_csv(d / "out" / "results.csv")


def _designs(rows=None):
    """The sweep's instances, at the axis values results.csv gives (or the same grid)."""
    base = caudal.Design.builtin()
    if rows is None:
        points = [(ar, sw) for ar in np.linspace(2.0, 12.0, 40) for sw in np.linspace(0, 60, 25)]
    else:
        points = [(float(r[AXES[0]]), float(r[AXES[1]])) for r in rows]
    return [base.replace(**{AXES[0]: ar, AXES[1]: sw}) for ar, sw in points]


def _same(structured, rows, num):
    assert len(structured) == len(rows)
    for m in caudal.METRIC_COLUMNS:
        want = np.array([num(r[m]) for r in rows])
        np.testing.assert_array_equal(structured[m], want, err_msg=m)
    assert list(structured["steady"]) == [r["steady"] == "true" for r in rows]
    assert list(structured["diverged"]) == [r["diverged"] for r in rows]


def test_a_batch_of_1000_designs_is_caudal_sweeps_results(cli_results):
    rows, num = cli_results
    designs = _designs(rows)
    assert len(designs) == 1000
    got = caudal.batch(designs, duration_s=4.0, dt_s=0.002, planar=True, backend="cpu")
    assert list(got["index"]) == list(range(1000))
    _same(got, rows, num)
    assert np.all(got["steady_surge_speed_m_s"] > 0)


def test_sweep_reads_a_file_or_its_text_as_caudal_sweep_does(cli_results, tmp_path):
    rows, num = cli_results
    from_text = caudal.sweep(SWEEP, backend="cpu")
    _same(from_text, rows, num)
    for a in AXES:
        np.testing.assert_array_equal(from_text[a], [num(r[a]) for r in rows])
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    from_file = caudal.sweep(path, backend="cpu")
    assert from_file.dtype == from_text.dtype
    for name in from_text.dtype.names:
        np.testing.assert_array_equal(from_file[name], from_text[name], err_msg=name)


def test_progress_is_told_until_the_batch_is_done():
    calls = []
    caudal.batch(_designs()[:300], duration_s=2.0, backend="cpu",
                 progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (300, 300)
    assert all(a <= b for (a, _), (b, _) in zip(calls, calls[1:]))


def test_an_exception_in_progress_is_raised_after_the_batch():
    def fail(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        caudal.batch(_designs()[:50], duration_s=1.0, backend="cpu", progress=fail)


def test_the_interpreter_runs_other_threads_while_a_batch_runs():
    designs = _designs()
    done = threading.Event()
    ticks = 0

    def run():
        caudal.batch(designs, duration_s=40.0, backend="cpu")
        done.set()

    t = threading.Thread(target=run)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    # Held, the interpreter would run this loop not at all until the batch returned.
    assert elapsed > 0.2 and ticks > 50, (elapsed, ticks)


def test_a_bad_backend_or_empty_batch_is_refused():
    with pytest.raises(ValueError, match="backend"):
        caudal.batch([caudal.Design.builtin()], backend="tpu")
    with pytest.raises(ValueError, match="no designs"):
        caudal.batch([])
    with pytest.raises(caudal.CaudalError, match=r"<sweep text>.*line 19"):
        caudal.sweep(SWEEP.replace("steps = 25", "steps = -1"))


def test_the_gpu_batch_agrees_with_the_cpu_batch():
    # The WGSL kernel runs in f32: the GPU agreement tests' tolerances (tests/all/gpu_agreement.rs).
    designs = _designs()[::16]
    cpu = caudal.batch(designs, duration_s=4.0, backend="cpu")
    try:
        gpu = caudal.batch(designs, duration_s=4.0, backend="gpu")
    except caudal.CaudalError as e:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"no GPU adapter here: {e}")
    np.testing.assert_allclose(gpu["steady_surge_speed_m_s"], cpu["steady_surge_speed_m_s"],
                               rtol=1e-3, atol=0)
    for m in ("propulsive_efficiency", "cost_of_transport_j_kg_m"):
        np.testing.assert_allclose(gpu[m], cpu[m], rtol=2e-3, atol=1e-5, err_msg=m)


def test_f32_lanes_agree_with_the_f64_batch():
    # The f32 lanes' tolerances are the GPU kernel's (tests/all/simd.rs checks 1,000 designs).
    designs = _designs()[::8]
    f64 = caudal.batch(designs, duration_s=4.0, backend="cpu")
    f32 = caudal.batch(designs, duration_s=4.0, backend="cpu", precision="f32")
    np.testing.assert_allclose(f32["steady_surge_speed_m_s"], f64["steady_surge_speed_m_s"],
                               rtol=1e-3, atol=0)
    np.testing.assert_allclose(f32["propulsive_efficiency"], f64["propulsive_efficiency"],
                               rtol=2e-3, atol=1e-5)
    with pytest.raises(ValueError, match="precision"):
        caudal.batch(designs, backend="cpu-scalar", precision="f32")
    with pytest.raises(ValueError, match="precision"):
        caudal.batch(designs, precision="f16")


def test_a_stopped_sweep_keeps_its_finished_chunks_and_resumes_to_the_commands_results(
        caudal_bin, tmp_path):
    """Python's sweep is the command's orchestration: stopped by its progress callback part way
    (the unfinished chunk dropped), the finished chunks are kept; resumed, it writes the
    results the command writes for the same sweep and chunks, byte for byte."""
    spec = tmp_path / "py-1000.toml"
    # Long enough a run that the callback, called at most ten times a second, is called
    # within its later chunks.
    spec.write_text(SWEEP.replace("duration_s = 4.0", "duration_s = 60.0"))
    subprocess.run(
        [caudal_bin, "sweep", spec, "--backend", "cpu", "--chunk", "300", "--out", tmp_path / "cli"],
        check=True, capture_output=True,
    )

    def stop_after_the_first_chunk(done, total):
        if done >= 300:
            raise KeyboardInterrupt

    out = tmp_path / "py"
    with pytest.raises(KeyboardInterrupt):
        caudal.sweep(spec, backend="cpu", chunk=300, out=out, progress=stop_after_the_first_chunk)
    work = tmp_path / ".py.sweep-work"
    assert (work / "checkpoint.json").is_file() and not (out / "results.csv").exists()
    kept = json.loads((work / "checkpoint.json").read_text())["done"]
    assert 1 <= kept < 4, kept
    # Without resume the kept chunks are not thrown away.
    with pytest.raises(caudal.CaudalError, match="resume"):
        caudal.sweep(spec, backend="cpu", chunk=300, out=out)
    got = caudal.sweep(spec, backend="cpu", chunk=300, out=out, resume=True)
    assert len(got) == 1000 and not work.exists()
    assert (out / "results.csv").read_bytes() == (tmp_path / "cli" / "results.csv").read_bytes()


def test_ctrl_c_stops_a_batch_within_half_a_second(tmp_path):
    """SIGINT during a long batch raises KeyboardInterrupt (catchable, no panic) within about
    half a second, in a fresh interpreter."""
    script = tmp_path / "long_batch.py"
    script.write_text(
        "import signal, sys, time\n"
        "import caudal\n"
        # A shell that starts a job in the background (nohup, `&`) ignores SIGINT in it, and
        # Python then leaves it ignored: restore Python's own handler.
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "designs = [caudal.Design.builtin()] * 20000\n"
        "print('ready', flush=True)\n"
        "try:\n"
        "    caudal.batch(designs, duration_s=60.0, backend='cpu')\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', time.monotonic(), flush=True)\n"
    )
    import signal
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.5)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert "interrupted" in out, (out, err)
    stopped = float(out.split("interrupted")[1].split()[0])
    assert stopped - sent < 0.5, stopped - sent
    assert "panic" not in err.lower(), err


def test_a_gpu_call_prints_nothing_about_a_display(tmp_path):
    """Without XDG_RUNTIME_DIR (a headless machine), a GPU batch prints no display warnings on
    stderr, and leaves the variable unset."""
    script = tmp_path / "gpu_quiet.py"
    script.write_text(
        "import os, caudal\n"
        "try:\n"
        "    caudal.batch([caudal.Design.builtin()] * 8, duration_s=0.2, backend='gpu')\n"
        "except caudal.CaudalError as e:\n"
        "    print('no adapter:', e)\n"
        "print('XDG_RUNTIME_DIR' in os.environ)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "XDG_RUNTIME_DIR"}
    done = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().endswith("False"), done.stdout
    assert "XDG_RUNTIME_DIR" not in done.stderr, done.stderr
