"""Check our Phantom dump reader against sarracen's `read_phantom` on one dump.

    cargo xtask analyse DUMP --out OUT --r-min 6 --r-max 14 --bins 16 [--positions-only]
    python examples/sarracen_phantom.py DUMP OUT/<stem>_particles.parquet \
        OUT/<stem>_profile.csv --r-in 6 --r-out 14 --bins 16

`<stem>` is the dump's file name with dots made underscores. The script reads DUMP with
sarracen (which drops particles with h <= 0, as our reader does), converts it to our code
units with the factors our reader uses (length udist/au, mass umass/M_sun, both in the IAU
values of sph-core's `units`; time sqrt(L^3/M), so that G = 1 in both), and exits with
status 1 unless

- both hold the same particles in the same order, and x, y, z, h (and vx, vy, vz where the
  dump has them) agree to round-off: the conversion is one multiplication in both codes,
  and the time factor's cube may round differently, so 2 ulp (4.5e-16 relative);
- Σ(R) agrees: sarracen.disc.surface_density on the converted particles against our
  profile, bin by bin, within what a particle on a bin edge can move (its mass over the
  bin's area) plus 1e-12 relative, as examples/sarracen_profile.py allows.
"""

import argparse
import sys

import numpy as np
import pandas as pd
import sarracen

AU_M = 1.495978707e11       # sph-core/src/units.rs
MSUN_KG = 1.98840987e30
ROUND_OFF = 4.5e-16


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dump")
    ap.add_argument("particles", help="<stem>_particles.parquet from `cargo xtask analyse`")
    ap.add_argument("profile", help="<stem>_profile.csv from `cargo xtask analyse`")
    ap.add_argument("--r-in", type=float, required=True)
    ap.add_argument("--r-out", type=float, required=True)
    ap.add_argument("--bins", type=int, required=True)
    args = ap.parse_args()

    result = sarracen.read_phantom(args.dump)
    sdf = result[0] if isinstance(result, list) else result
    params = sdf.params
    length = params["udist"] * 1e-2 / AU_M
    mass = params["umass"] * 1e-3 / MSUN_KG
    velocity = length / np.sqrt(length ** 3 / mass)
    ours = pd.read_parquet(args.particles)
    print(f"{args.dump}: sarracen reads {len(sdf)} active particles, ours {len(ours)}; "
          f"columns {list(sdf.columns)}")
    if len(sdf) != len(ours):
        print("the two readers hold different numbers of particles", file=sys.stderr)
        return 1
    failed = False
    columns = [("x", length), ("y", length), ("z", length), ("h", length)]
    columns += [(v, velocity) for v in ("vx", "vy", "vz") if v in sdf.columns]
    for name, factor in columns:
        theirs = sdf[name].to_numpy(dtype=np.float64) * factor
        mine = ours[name].to_numpy()
        scale = np.maximum(np.abs(theirs), np.finfo(float).tiny)
        worst = np.max(np.abs(mine - theirs) / scale)
        ok = worst <= ROUND_OFF
        failed |= not ok
        print(f"  {name:>2}: largest relative difference {worst:.2e} "
              f"({'within' if ok else 'BEYOND'} {ROUND_OFF:.1e})")
    if any(v not in sdf.columns for v in ("vx", "vy", "vz")) and "vx" in ours.columns:
        print("our reader has velocities sarracen does not", file=sys.stderr)
        failed = True

    converted = sarracen.SarracenDataFrame(
        pd.DataFrame({c: sdf[c].to_numpy(dtype=np.float64) * length for c in ("x", "y", "z", "h")}),
        params={"mass": float(params["massoftype"]) * mass, "hfact": float(params["hfact"])})
    sigma, mid = sarracen.disc.surface_density(
        converted, r_in=args.r_in, r_out=args.r_out, bins=args.bins, retbins=True)
    profile = pd.read_csv(args.profile)
    if len(profile) != args.bins:
        print(f"{args.profile}: {len(profile)} bins, expected {args.bins}", file=sys.stderr)
        return 1
    if not np.allclose(0.5 * (profile.r_inner + profile.r_outer), mid, rtol=1e-12, atol=1e-12):
        print("the two profiles' bins differ", file=sys.stderr)
        return 1
    area = np.pi * (profile.r_outer ** 2 - profile.r_inner ** 2)
    allowed = float(params["massoftype"]) * mass / area + 1e-12 * np.abs(sigma)
    diff = np.abs(profile.sigma.to_numpy() - sigma)
    bad = diff > allowed
    print(f"  Σ(R): {args.bins} bins, largest |diff| / allowed {np.max(diff / allowed):.2e}, "
          f"{bad.sum()} beyond")
    if bad.any() or failed:
        print(f"{args.dump}: our reader and sarracen disagree", file=sys.stderr)
        return 1
    print(f"{args.dump}: our reader agrees with sarracen")
    return 0


if __name__ == "__main__":
    sys.exit(main())
