"""Check a Figure 5 Σ map of ours against sarracen's rendering of the same particles.

    python examples/sarracen_map.py SNAPSHOT.parquet MAP.parquet

MAP.parquet is the Σ map a planet-disc case keeps beside its record
(`<out>/records/<case>.map.parquet`: one row per cell, row-major from the lower left
corner, columns x_au, y_au (the cell centre) and sigma_msun_per_au2; the extent and the
cell counts in its metadata). SNAPSHOT.parquet is the same case's last snapshot
(`<out>/snapshots/<case>_t<end>yr.parquet`), from whose particles the map was made.

In 2D the SPH density is the surface density, so sarracen's `interpolate_2d` of `rho`
without normalisation, Σ(x) = Σ_j m_j W(|x − x_j|, h_j), is the estimator our map
uses, on the same cell centres. The script exits with status 1 where the two differ.

Tolerance. The same sum of the same terms, in another order and with the kernel written
another way: they agree to round-off, which is relative to the largest terms of a cell's
sum, not to the cell's value (near the kernel's edge W ∝ (2 − q)³ amplifies the round-off
of q). So each cell may differ by 1e-12 of the map's peak; the differences found are a few
1e-14 of it.
"""

import argparse
import sys

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import sarracen
from sarracen.interpolate import interpolate_2d


def metadata(path: str) -> dict:
    return {k.decode(): v.decode() for k, v in pq.read_metadata(path).metadata.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("map", help="records/<case>.map.parquet")
    args = ap.parse_args()

    meta = metadata(args.map)
    nx, ny = (int(n) for n in meta["cells"].split())
    ours = pd.read_parquet(args.map)
    if len(ours) != nx * ny:
        print(f"{args.map}: {len(ours)} rows, its metadata says {nx} × {ny} cells",
              file=sys.stderr)
        return 1
    x = ours.x_au.to_numpy().reshape(ny, nx)
    y = ours.y_au.to_numpy().reshape(ny, nx)
    sigma = ours.sigma_msun_per_au2.to_numpy().reshape(ny, nx)
    dx, dy = x[0, 1] - x[0, 0], y[1, 0] - y[0, 0]
    xlim = (float(x[0, 0] - 0.5 * dx), float(x[0, -1] + 0.5 * dx))
    ylim = (float(y[0, 0] - 0.5 * dy), float(y[-1, 0] + 0.5 * dy))

    snap = metadata(args.snapshot)
    sdf = sarracen.SarracenDataFrame(pd.read_parquet(args.snapshot),
                                     params={"hfact": float(snap["hfact"])})
    print(f"{args.snapshot}: {len(sdf)} particles, t = {float(snap['time_years']):g} yr; "
          f"{args.map}: {nx} × {ny} cells over x {xlim}, y {ylim} au")
    if sdf.get_dim() != 2:
        print("expected a 2D snapshot", file=sys.stderr)
        return 1
    theirs = interpolate_2d(sdf, "rho", x_pixels=nx, y_pixels=ny, xlim=xlim, ylim=ylim,
                            normalize=False, backend="cpu")
    peak = float(np.max(sigma))
    if not peak > 0.0:
        print(f"{args.map}: no positive value", file=sys.stderr)
        return 1
    diff = np.abs(theirs - sigma)
    allowed = 1e-12 * peak
    worst = np.unravel_index(np.argmax(diff), diff.shape)
    print(f"peak Σ {peak:.10e} (sarracen {np.max(theirs):.10e}) M_sun/au²; largest |diff| "
          f"{diff[worst]:.3e} = {diff[worst] / peak:.2e} of the peak, at x = "
          f"{x[worst]:.3f}, y = {y[worst]:.3f} au")
    bad = diff > allowed
    if bad.any():
        print(f"{bad.sum()} of {nx * ny} cells differ by more than 1e-12 of the peak",
              file=sys.stderr)
        return 1
    print(f"all {nx * ny} cells agree within 1e-12 of the peak")
    return 0


if __name__ == "__main__":
    sys.exit(main())
