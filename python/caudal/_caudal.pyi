"""Type stubs of the compiled half of caudal (caudal._caudal)."""

import os
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

__version__: str

class CaudalError(Exception):
    """An error caudal reports: a bad file (named, with its line or key), a bad argument, a
    failed solve."""

class DivergedError(CaudalError):
    """A simulation left the model's domain; the message says where and why."""

class Design:
    """A swimmer design (caudal-design/1). Immutable: ``replace`` returns a new design."""

    @staticmethod
    def builtin(name: str = "mcmastercarp") -> Design:
        """A built-in design by name (``mcmastercarp``, the thesis' prototype)."""
    @staticmethod
    def load(path: str | os.PathLike[str]) -> Design:
        """A design file (TOML), its ``base`` resolved, validated."""
    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> Design:
        """A design from TOML text."""
    def replace(self, **values: float) -> Design:
        """A copy with design keys set (``replace(**{"caudal_fin.aspect_ratio": 9.0})``),
        validated. Unknown keys raise KeyError naming the nearest key; values out of bounds
        raise ValueError naming the key and its range."""
    def __getitem__(self, key: str) -> float:
        """The value of a design key (KeyError if unknown or absent from this design)."""
    @property
    def name(self) -> str: ...
    def inspect(self) -> dict[str, Any]:
        """The derived quantities ``caudal inspect`` reports: masses, inertia, added masses,
        the equivalent spheroid, fin planforms and lift slopes."""
    def to_toml(self) -> str:
        """The design as a complete caudal-design/1 file."""
    def __eq__(self, other: object) -> bool: ...

class Run:
    """A swimmer-run/1 run: metadata (run.toml) and kinematics (kinematics.csv)."""

    def __init__(
        self, meta: dict[str, Any], kinematics: dict[str, npt.ArrayLike]
    ) -> None:
        """A run from run.toml's keys (``name``, ``frame_rate_hz`` and ``fluid`` at least)
        and kinematics columns (``t_s``, ``x_m``, ``y_m``, ``psi_rad``, ``theta_tp_rad``,
        ``h_tp_m``, ``theta_cf_rad``, ``h_cf_m`` at least), checked as a run read from disk."""
    @property
    def name(self) -> str: ...
    @property
    def meta(self) -> dict[str, Any]:
        """run.toml's keys."""
    @property
    def kinematics(self) -> dict[str, npt.NDArray[np.float64]]:
        """Column name to a float64 array, in the file's order."""
    @property
    def summary(self) -> dict[str, Any] | None:
        """A simulated run's summary (summary.json); None for a recorded run."""
    def to_pandas(self) -> Any:
        """The kinematics as a pandas DataFrame (pandas must be installed)."""
    def write(self, path: str | os.PathLike[str]) -> None:
        """Writes the run directory (new, empty, or a run caudal wrote), atomically."""
    def __len__(self) -> int: ...

class _Diagnosed:
    def json(self) -> str: ...
    def calibrated_design(self) -> Design: ...
    @property
    def in_sample(self) -> bool: ...
    def write(self, path: str) -> None: ...

def read_run(path: str | os.PathLike[str]) -> Run:
    """Reads a swimmer-run/1 run directory."""

def keys() -> list[dict[str, Any]]: ...
def metric_columns() -> list[str]: ...
def simulate(
    design: Design,
    freq_hz: float | None,
    amp_deg: float | None,
    bias_deg: float | None,
    duration_s: float,
    dt_s: float,
    frame_rate_hz: float,
    planar: bool,
    heading_deg: float,
    name: str,
) -> Run: ...
def batch(
    designs: list[Design],
    duration_s: float,
    dt_s: float,
    planar: bool,
    backend: str,
    precision: str,
    progress: Callable[[int, int], Any] | None,
) -> tuple[dict[str, Any], str]: ...
def sweep(
    path: str | None,
    text: str | None,
    backend: str,
    precision: str,
    progress: Callable[[int, int], Any] | None,
    out: str | None = None,
    resume: bool = False,
    chunk: int | None = None,
) -> tuple[list[str], dict[str, Any], str]: ...
def fit(
    collection: str,
    design: Design,
    train: list[str],
    test: list[str],
    free: list[str],
    max_iter: int,
    backend: str,
    window_s: float,
    shooting: bool,
    drive: str,
) -> tuple[str, Design]: ...
def diagnose(
    collection: str,
    design: Design,
    train: list[str],
    test: list[str],
    calibrate: bool,
    seed: int,
    backend: str,
    max_iter: int,
    drive: str,
    progress: Callable[[str], Any] | None,
) -> _Diagnosed: ...
