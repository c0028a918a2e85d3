"""Read an sph-av particle snapshot with sarracen and check our Σ(R) against sarracen's.

    python examples/sarracen_profile.py SNAPSHOT.parquet OURS.csv --r-in 6 --r-out 14 \
        --bins 16 --map sigma_map.png

SNAPSHOT.parquet is any snapshot the experiments write (`<out>/snapshots/`, columns x, y,
vx, vy, h, rho, m, id, av_multiplier; code units: au, M_sun, G = 1, stated in the file's
metadata). OURS.csv is our own profile of the same snapshot over the same annuli:

    cargo xtask profile SNAPSHOT.parquet --r-min 6 --r-max 14 --bins 16 > OURS.csv

The script loads the snapshot with pandas into a SarracenDataFrame, computes the surface
density with `sarracen.disc.surface_density`, renders the Σ map (in 2D the SPH density is
the surface density) and exits with status 1 if the two profiles disagree.

Tolerance. Both are the same estimator, the mass in each annulus over its area, so they
agree to round-off except where a particle's radius rounds to opposite sides of a bin edge
in the two codes (ours bins by floor((r − r_in)/Δr), sarracen through pandas.cut on the
edges). Such a particle moves at most its own mass from one bin to the next: a bin may
differ by m_max / (its area) and, beyond that, by 1e-12 relative.
"""

import argparse
import sys

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import sarracen


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("ours", help="CSV from `cargo xtask profile`")
    ap.add_argument("--r-in", type=float, required=True)
    ap.add_argument("--r-out", type=float, required=True)
    ap.add_argument("--bins", type=int, required=True)
    ap.add_argument("--map", help="write the rendered Σ map to this PNG")
    args = ap.parse_args()

    meta = {k.decode(): v.decode() for k, v in pq.read_metadata(args.snapshot).metadata.items()}
    hfact = float(meta["hfact"])
    sdf = sarracen.SarracenDataFrame(pd.read_parquet(args.snapshot), params={"hfact": hfact})
    print(f"{args.snapshot}: {len(sdf)} particles, t = {float(meta['time_years']):g} yr, "
          f"{meta['units']}; sarracen sees x={sdf.xcol}, y={sdf.ycol}, h={sdf.hcol}, "
          f"m={sdf.mcol}, rho={sdf.rhocol}, dimensions {sdf.get_dim()}")
    if sdf.get_dim() != 2:
        print("expected a 2D snapshot", file=sys.stderr)
        return 1

    sigma, mid = sarracen.disc.surface_density(
        sdf, r_in=args.r_in, r_out=args.r_out, bins=args.bins, retbins=True)
    ours = pd.read_csv(args.ours)
    if len(ours) != args.bins:
        print(f"{args.ours}: {len(ours)} bins, expected {args.bins}", file=sys.stderr)
        return 1
    ours_mid = 0.5 * (ours.r_inner + ours.r_outer)
    if not np.allclose(ours_mid, mid, rtol=1e-12, atol=1e-12):
        print("the two profiles' bins differ", file=sys.stderr)
        return 1
    area = np.pi * (ours.r_outer ** 2 - ours.r_inner ** 2)
    allowed = sdf["m"].max() / area + 1e-12 * np.abs(sigma)
    diff = np.abs(ours.sigma.to_numpy() - sigma)
    print(" R (au)    Σ ours (M_sun/au²)   Σ sarracen       |diff| / allowed")
    for r, a, b, d, lim in zip(mid, ours.sigma, sigma, diff, allowed):
        print(f"{r:7.3f}   {a:.10e}   {b:.10e}   {d / lim:.2e}")
    if args.map:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        ax = sdf.render("rho", xlim=(-args.r_out, args.r_out), ylim=(-args.r_out, args.r_out),
                        log_scale=True, cbar_kws={"label": "Σ (M_sun/au²)"})
        ax.set_xlabel("x (au)")
        ax.set_ylabel("y (au)")
        ax.set_aspect("equal")
        plt.savefig(args.map, dpi=120, bbox_inches="tight")
        print(f"Σ map written to {args.map}")
    bad = diff > allowed
    if bad.any():
        print(f"{bad.sum()} of {args.bins} bins disagree beyond the tolerance", file=sys.stderr)
        return 1
    print(f"all {args.bins} bins agree (largest |diff| / allowed {np.max(diff / allowed):.2e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
