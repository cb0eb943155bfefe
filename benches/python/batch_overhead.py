"""The Python batch against the same batch from Rust: instance-steps per second.

    python benches/python/batch_overhead.py [--grid 80 50] [--duration-s 20] [--repeat 5]

The same designs (the built-in design with caudal fin aspect ratio and leading-edge sweep set
on a grid, built before timing) are run as one batch on the CPU runner by
`benches/batch_designs.rs` (`sweep::run_designs`, timed around the call) and by
`caudal.batch` (timed around the call), interleaved, each in its own warm process. Build
both at release first: `cargo bench --bench batch_designs --no-run` is done here; install
the package with `pip install ./python` (or `maturin develop --release` in python/).
"""

import argparse
import pathlib
import re
import statistics
import subprocess
import time

import numpy as np

import caudal

REPO = pathlib.Path(__file__).resolve().parents[2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grid", type=int, nargs=2, default=[80, 50])
    p.add_argument("--duration-s", type=float, default=20.0)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    n_ar, n_sweep = args.grid

    base = caudal.Design.builtin()
    designs = [
        base.replace(**{"caudal_fin.aspect_ratio": 2.0 + 10.0 * i / max(n_ar - 1, 1),
                        "caudal_fin.sweep_le_deg": 60.0 * j / max(n_sweep - 1, 1)})
        for i in range(n_ar) for j in range(n_sweep)
    ]
    steps = round(args.duration_s / 0.002)
    rust_cmd = ["cargo", "bench", "-q", "--bench", "batch_designs", "--",
                str(n_ar), str(n_sweep), str(args.duration_s), "1"]
    subprocess.run(rust_cmd[:5] + ["--no-run"], cwd=REPO, check=True)
    caudal.batch(designs[:64], duration_s=1.0, backend="cpu")  # warm the thread pool
    rust, python = [], []
    for _ in range(args.repeat):
        out = subprocess.run(rust_cmd, cwd=REPO, check=True, capture_output=True, text=True)
        rust.append(float(re.search(r"([0-9.e+]+) instance-steps/s", out.stdout).group(1)))
        t0 = time.perf_counter()
        got = caudal.batch(designs, duration_s=args.duration_s, dt_s=0.002, planar=True,
                           backend="cpu")
        python.append(len(designs) * steps / (time.perf_counter() - t0))
        assert np.all(got["diverged"] == "")
    med = statistics.median
    print(f"{len(designs)} instances x {steps} steps, planar, CPU runner, "
          f"{args.repeat} interleaved runs")
    print(f"  Rust   (sweep::run_designs) median {med(rust):.4g}  best {max(rust):.4g} "
          "instance-steps/s")
    print(f"  Python (caudal.batch)       median {med(python):.4g}  best {max(python):.4g} "
          "instance-steps/s")
    print(f"  Python / Rust: median {med(python) / med(rust):.3f}, "
          f"best {max(python) / max(rust):.3f}")


if __name__ == "__main__":
    main()
