"""A sweep of caudal fin aspect ratio against leading-edge sweep, drawn as a heatmap.

    python examples/python/sweep_and_plot.py [SWEEP.toml] [--out sweep.png]

Without a sweep file it runs the built-in one (designs/sweep/ar-sweep.toml: 273 instances of
20 s). Writes a PNG of the steady surge speed over the two axes, the best design marked.
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # headless: a file, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import caudal  # noqa: E402

AR, SWEEP = "caudal_fin.aspect_ratio", "caudal_fin.sweep_le_deg"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", nargs="?", help="a caudal-sweep/1 file (default: the built-in)")
    p.add_argument("--metric", default="steady_surge_speed_m_s", choices=caudal.METRIC_COLUMNS)
    p.add_argument("--backend", default="auto")
    p.add_argument("--out", default="sweep.png")
    args = p.parse_args()

    results = caudal.sweep(args.sweep, backend=args.backend)
    ars = np.unique(results[AR])
    sweeps = np.unique(results[SWEEP])
    grid = np.full((len(sweeps), len(ars)), np.nan)
    for r in results:
        grid[np.searchsorted(sweeps, r[SWEEP]), np.searchsorted(ars, r[AR])] = r[args.metric]
    best = results[np.nanargmax(results[args.metric])]
    diverged = int(np.sum(results["diverged"] != ""))

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    mesh = ax.pcolormesh(ars, sweeps, grid, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=args.metric)
    ax.plot(best[AR], best[SWEEP], "w*", markersize=14, markeredgecolor="k")
    ax.set_xlabel("caudal fin aspect ratio")
    ax.set_ylabel("leading-edge sweep (deg)")
    ax.set_title(f"{len(results)} designs: best {best[args.metric]:.4g} at "
                 f"AR {best[AR]:.2f}, sweep {best[SWEEP]:.0f}°"
                 + (f" ({diverged} diverged)" if diverged else ""))
    fig.savefig(args.out, dpi=120)
    print(f"{len(results)} instances; best {args.metric} {best[args.metric]:.5g} at "
          f"AR {best[AR]:.3f}, sweep {best[SWEEP]:.1f} deg; wrote {args.out}")


if __name__ == "__main__":
    main()
