"""caudal from Python: design, simulate, sweep, fit and diagnose compliant thunniform swimmers.

A thin layer over the caudal Rust library (the physics of Wahab 2008, MIT): every function
here calls the library the ``caudal`` command line calls, so a result from Python is the
command's result for the same arguments. Arrays are numpy arrays; runs are read and written
in the swimmer-run/1 format.

>>> import caudal
>>> d = caudal.Design.builtin("mcmastercarp").replace(**{"caudal_fin.aspect_ratio": 9.0})
>>> run = caudal.simulate(d, duration_s=5.0, planar=True)
>>> run.kinematics["u_m_s"][-1] > 0
True
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from . import _caudal
from ._caudal import CaudalError, Design, DivergedError, Run, read_run

__version__ = _caudal.__version__


class _NoDisplay:
    """Around a call that may open the GPU: on a headless machine Mesa's Vulkan drivers probe
    for a Wayland display and print "XDG_RUNTIME_DIR is invalid or not set" twice when that
    variable is unset. caudal never opens a display: for the call's length an absolute path
    that does not exist makes the probe fail quietly (as the command line does); a value the
    user set is left alone."""

    _PATH = "/nonexistent/caudal-has-no-display"

    def __init__(self, backend: str) -> None:
        self.set = backend != "cpu" and "XDG_RUNTIME_DIR" not in os.environ

    def __enter__(self) -> None:
        if self.set:
            os.environ["XDG_RUNTIME_DIR"] = self._PATH

    def __exit__(self, *exc: object) -> None:
        if self.set and os.environ.get("XDG_RUNTIME_DIR") == self._PATH:
            del os.environ["XDG_RUNTIME_DIR"]

__all__ = [
    "CaudalError",
    "Design",
    "Diagnosis",
    "DivergedError",
    "FitReport",
    "Run",
    "batch",
    "diagnose",
    "fit",
    "keys",
    "read_run",
    "simulate",
    "sweep",
]

_log = logging.getLogger("caudal")

#: The metric columns of a batch or sweep, in ``results.csv``'s order.
METRIC_COLUMNS: tuple[str, ...] = tuple(_caudal.metric_columns())


def keys() -> list[dict[str, Any]]:
    """Every numeric design key: ``key``, ``unit``, ``lower``, ``upper``, ``lower_open``,
    ``narrowed_by_other_keys``, ``default``, ``default_source`` and ``meaning`` (as
    ``caudal keys --json``)."""
    return _caudal.keys()


def _names(runs: Iterable[str] | str | None) -> list[str]:
    if runs is None:
        return []
    if isinstance(runs, str):
        return [runs]
    return [str(r) for r in runs]


def _design(design: Design | str | os.PathLike | None) -> Design:
    if design is None:
        return Design.builtin("mcmastercarp")
    if isinstance(design, Design):
        return design
    return Design.load(os.fspath(design))


def simulate(
    design: Design | str | os.PathLike | None = None,
    *,
    freq_hz: float | None = None,
    amp_deg: float | None = None,
    bias_deg: float | None = None,
    duration_s: float = 30.0,
    dt_s: float = 0.002,
    frame_rate_hz: float = 30.0,
    planar: bool = False,
    heading_deg: float = 0.0,
    name: str = "run",
) -> Run:
    """One swimmer from rest, as ``caudal simulate`` swims it.

    ``design`` is a :class:`Design`, a design file's path, or None for the built-in
    McMasterCarp. ``freq_hz``, ``amp_deg`` and ``bias_deg`` replace the design's tail
    command; ``planar`` holds heave, roll and pitch. Returns the :class:`Run` (its
    ``kinematics`` a dict of numpy arrays, its ``summary`` a dict). Raises
    :class:`DivergedError` if the state leaves the model's domain.
    """
    return _caudal.simulate(
        _design(design),
        freq_hz,
        amp_deg,
        bias_deg,
        float(duration_s),
        float(dt_s),
        float(frame_rate_hz),
        bool(planar),
        float(heading_deg),
        str(name),
    )


def _structured(columns: Mapping[str, Any], axes: Sequence[str]) -> np.ndarray:
    n = len(columns["index"])
    width = max([len(s) for s in columns["diverged"]] + [1])
    dtype = (
        [("index", np.int64)]
        + [(a, np.float64) for a in axes]
        + [(m, np.float64) for m in METRIC_COLUMNS]
        + [("steady", np.bool_), ("diverged", f"U{width}")]
    )
    out = np.empty(n, dtype=dtype)
    for name, _ in dtype:
        out[name] = columns[name]
    return out


def batch(
    designs: Sequence[Design],
    *,
    duration_s: float = 20.0,
    dt_s: float = 0.002,
    planar: bool = True,
    backend: str = "auto",
    precision: str = "f64",
    progress: Callable[[int, int], Any] | None = None,
) -> np.ndarray:
    """Designs swum from rest with their own tail commands as one batch, as a sweep's
    instances are.

    Returns a structured array, one row per design in order, with ``index``, the metrics of
    :data:`METRIC_COLUMNS` (NaN where undefined), ``steady`` and ``diverged`` (why the
    instance diverged, empty where it did not: a diverging instance is flagged and the batch
    goes on). ``backend`` is ``"auto"`` (a real GPU if one opens, else the CPU), ``"gpu"``,
    ``"cpu"`` or ``"cpu-scalar"``; ``precision="f32"`` runs the CPU runner in f32 lanes
    (twice as many a register, within the GPU kernel's tolerances of the f64 reference). The
    interpreter is released while the batch runs; ``progress(done, total)`` is called at most
    ten times a second.
    """
    designs = list(designs)
    if not all(isinstance(d, Design) for d in designs):
        raise TypeError("batch: every design must be a caudal.Design")
    with _NoDisplay(str(backend)):
        cols, line = _caudal.batch(
            designs, float(duration_s), float(dt_s), bool(planar), str(backend), str(precision),
            progress,
        )
    _log.info("batch: %s", line)
    return _structured(cols, [])


def sweep(
    path_or_spec: str | os.PathLike | None = None,
    *,
    backend: str = "auto",
    precision: str = "f64",
    progress: Callable[[int, int], Any] | None = None,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    chunk: int | None = None,
) -> np.ndarray:
    """A sweep file run as ``caudal sweep`` runs it: in chunks, by the same orchestration.

    ``path_or_spec`` is a caudal-sweep/1 file's path, the file's TOML text (a string with a
    newline), or None for the built-in ``designs/sweep/ar-sweep.toml``. Returns a structured
    array with ``index``, one field per axis (the design key), the metrics, ``steady`` and
    ``diverged``: the columns of the command's ``results.csv``.

    With ``out`` the command's files (``results.csv``, ``summary.json``, heatmaps) are written
    to that directory, and each finished chunk is kept beside it until they are: a run stopped
    between chunks (an exception raised by ``progress``, or Ctrl-C) raises that exception and
    finishes later with ``resume=True``, as ``caudal sweep --resume`` does. ``chunk`` sets the
    instances per chunk (default: what fits half the available memory, at most 16384).
    """
    text = None
    path = None
    if isinstance(path_or_spec, str) and "\n" in path_or_spec:
        text = path_or_spec
    elif path_or_spec is not None:
        path = os.fspath(path_or_spec)
    with _NoDisplay(str(backend)):
        axes, cols, line = _caudal.sweep(
            path, text, str(backend), str(precision), progress,
            None if out is None else os.fspath(out), bool(resume), chunk,
        )
    _log.info("sweep: %s", line)
    return _structured(cols, axes)


@dataclass(frozen=True)
class FitReport:
    """A fit's ``caudal-fit/1`` report with the fitted design.

    ``coefficients`` and ``std`` map each free coefficient (a design key) to its output-error
    estimate and standard deviation; ``correlations`` is their correlation matrix in
    ``names``' order; ``heldout_nrmse`` maps a stage (``nominal``, ``qp``,
    ``output_error``) to the NRMSE per channel (u, v, r) of the held-out runs replayed free,
    ``heldout_windowed_nrmse`` the same in re-initialised windows; ``report`` is the whole
    report as ``caudal fit`` writes it.
    """

    report: dict[str, Any]
    fitted_design: Design
    names: list[str] = field(init=False)
    coefficients: dict[str, float] = field(init=False)
    std: dict[str, float] = field(init=False)
    bounds: dict[str, tuple[float, float]] = field(init=False)
    correlations: np.ndarray = field(init=False)
    heldout_nrmse: dict[str, dict[str, float]] = field(init=False)
    heldout_windowed_nrmse: dict[str, dict[str, float]] = field(init=False)
    train_runs: list[str] = field(init=False)
    heldout_runs: list[str] = field(init=False)

    def __post_init__(self) -> None:
        r = self.report
        names = list(r["free_order"])
        nan = float("nan")

        def num(x: Any) -> float:
            return nan if x is None else float(x)

        u = r["uncertainty"]
        set_ = object.__setattr__
        set_(self, "names", names)
        set_(self, "coefficients", {n: num(r["free"][n]["value"]) for n in names})
        set_(self, "std", {n: num(s) for n, s in zip(names, u["std"])})
        set_(
            self,
            "bounds",
            {n: (num(r["free"][n]["lower"]), num(r["free"][n]["upper"])) for n in names},
        )
        corr = np.array(
            [[num(x) for x in row] for row in u["correlation"]], dtype=np.float64
        ).reshape(len(names), len(names))
        set_(self, "correlations", corr)
        stage = lambda m: {  # noqa: E731
            s: {c: num(v) for c, v in ch.items()} for s, ch in m.items()
        }
        set_(self, "heldout_nrmse", stage(r["heldout"]))
        set_(self, "heldout_windowed_nrmse", stage(r["heldout_windowed"]))
        set_(self, "train_runs", list(r["train_runs"]))
        set_(self, "heldout_runs", list(r["heldout_runs"]))

    def to_json(self) -> str:
        """The report as ``caudal fit`` writes it (``<stem>.fit.json``)."""
        return json.dumps(self.report, indent=2, sort_keys=True) + "\n"


def fit(
    collection: str | os.PathLike,
    design: Design | str | os.PathLike | None = None,
    *,
    train: Iterable[str] | None = None,
    test: Iterable[str] | None = None,
    free: Iterable[str] | None = None,
    max_iter: int = 60,
    backend: str = "auto",
    window_s: float = 3.0,
    shooting: bool = False,
    drive: str = "fin",
) -> FitReport:
    """Hydrodynamic coefficients fitted to a collection of recorded runs, as ``caudal fit``
    fits them: equation error as a bounded least squares (Clarabel), then output error over
    the training runs; the held-out runs predicted.

    ``train`` and ``test`` name runs (default: all but the last, and the last); ``free``
    names the design keys to fit (default: the axial and lateral drag scales, the fin's lift
    slope scale, the sway and yaw added-mass scales). Returns a :class:`FitReport`.
    """
    with _NoDisplay(str(backend)):
        text, fitted = _caudal.fit(
            os.fspath(collection),
            _design(design),
            _names(train),
            _names(test),
            _names(free),
            int(max_iter),
            str(backend),
            float(window_s),
            bool(shooting),
            str(drive),
        )
    return FitReport(json.loads(text), fitted)


class Diagnosis:
    """A diagnosis of the sim-to-real gap, as ``caudal diagnose`` makes it.

    ``verdict`` is one of ``effects``, ``parametric_only``, ``none`` and ``unexplained``;
    ``effects`` the effects chosen; ``cautions`` what makes the verdict less certain (many
    windows outside the calibration's envelope, a residual the effects leave above the null);
    ``candidates`` each catalog group's statistic, null
    percentile and inclusion frequency; ``gap_map`` the held-out force residual energy per row
    as an array indexed [channel (X, Y, N), support, phase, before/after] with its labels in
    ``gap_map_axes``; ``calibrated_design`` the design to carry forward; ``report`` the whole
    ``diagnosis.json``. ``write(path)`` writes the command's output directory.
    """

    def __init__(self, diagnosed: Any) -> None:
        self._diagnosed = diagnosed
        self.report: dict[str, Any] = json.loads(diagnosed.json())
        v = self.report["verdict"]
        self.verdict: str = v["kind"]
        self.effects: list[str] = list(v["effects"])
        self.classes: list[list[str]] = [list(c) for c in v.get("classes", [])]
        self.words: str = v["words"]
        self.cautions: list[str] = list(v.get("cautions", []))
        self.candidates: list[dict[str, Any]] = list(self.report["groups"])
        self.in_sample: bool = diagnosed.in_sample
        self.calibrated_design: Design = diagnosed.calibrated_design()
        cells = self.report["force_gap_map"]
        channels = list(dict.fromkeys(c["channel"] for c in cells))
        supports = sorted({float(c["support_s"]) for c in cells})
        phases = list(dict.fromkeys(c["phase"] for c in cells))
        gap = np.full((len(channels), len(supports), len(phases), 2), np.nan)
        for c in cells:
            i = (
                channels.index(c["channel"]),
                supports.index(float(c["support_s"])),
                phases.index(c["phase"]),
            )
            gap[i] = (c["before"], c["after"])
        self.gap_map: np.ndarray = gap
        self.gap_map_axes: dict[str, list[Any]] = {
            "channel": channels,
            "support_s": supports,
            "phase": phases,
            "stage": ["before", "after"],
        }

    def write(self, path: str | os.PathLike) -> None:
        """Writes diagnosis.json, report.html, the gap maps, the overlay and calibrated.toml
        (and discrepancy.json when it calibrated) to the directory ``path`` atomically."""
        self._diagnosed.write(os.fspath(path))

    def __repr__(self) -> str:
        return f"caudal.Diagnosis({self.verdict!r}, effects={self.effects!r})"


def diagnose(
    collection: str | os.PathLike,
    design: Design | str | os.PathLike | None = None,
    *,
    train: Iterable[str] | None = None,
    test: Iterable[str] | None = None,
    calibrate: bool = False,
    seed: int = 1,
    backend: str = "auto",
    max_iter: int = 60,
    drive: str = "fin",
    progress: Callable[[str], Any] | None = None,
) -> Diagnosis:
    """The sim-to-real gap of a collection, as ``caudal diagnose`` finds it.

    With a design that carries no ``[calibration]`` (or ``calibrate=True``) it calibrates on
    this collection (the diagnosis is then in-sample); with a calibrated design
    (``Diagnosis.calibrated_design`` of a calibration, or a ``calibrated.toml``) it
    diagnoses the collection against it. ``progress(stage)`` is told each stage's name.
    """
    with _NoDisplay(str(backend)):
        diagnosed = _caudal.diagnose(
            os.fspath(collection),
            _design(design),
            _names(train),
            _names(test),
            bool(calibrate),
            int(seed),
            str(backend),
            int(max_iter),
            str(drive),
            progress,
        )
    return Diagnosis(diagnosed)
