"""How often the Monte Carlo agreement tests fail a correct renderer: their size, measured.

Usage::

    python benchmarks/mc_test_size.py [--seeds 8] [--spp 128] [--reps 300] [--first 1000]

The heavy-tailed case of tests/test_montecarlo.py (``_peaked_scene``: Henyey-Greenstein g = 0.95, a
point light inside the medium, 6 x 6 pixels, one bounce) is rendered ``reps`` times with ``seeds``
independent seeds of ``spp`` samples each and compared with the marcher (step 0.0025, exact to far
below the noise) by three tests:

* ``pooled``: tests/mc_stats.py's ``pooled_pvalue`` (t-tests of tile means over the seeds);
* ``chi2``: the per-pixel chi-square on each pixel's sample standard error (all ``seeds x spp`` paths);
* ``batch``: per-pixel batch means (a t-statistic over the seeds per pixel, as normal quantiles,
  chi-square over the pixels).

For each it prints the fraction of replicates rejected at alpha = 0.1, 0.05, 0.01, 0.001 (a test of the
right size rejects a fraction alpha) and the Kolmogorov-Smirnov p-value of its p-values against uniform.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import volkit  # noqa: E402
from volkit import montecarlo as MC  # noqa: E402
from mc_stats import pooled_pvalue  # noqa: E402
from test_montecarlo import _peaked_scene  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--spp", type=int, default=128)
    p.add_argument("--reps", type=int, default=300)
    p.add_argument("--first", type=int, default=1000, help="first seed (replicates use disjoint seeds)")
    args = p.parse_args(argv)
    n, spp = args.seeds, args.spp
    scene = _peaked_scene()
    ref = volkit.render(scene, 6, 6, step=0.0025, threshold=0.0, shadow_step=0.0025).radiance
    pv = {"pooled": [], "chi2": [], "batch": []}
    t0 = time.perf_counter()
    for r in range(args.reps):
        ims, m2 = [], []
        for j in range(n):
            im = MC.path_trace(scene, 6, 6, spp=spp, max_bounces=1, seed=args.first + r * n + j)
            ims.append(im.radiance)
            m2.append(im.info["stderr"] ** 2 * (spp - 1) + im.radiance ** 2)  # the paths' mean of L^2
        ims = np.array(ims)
        pv["pooled"].append(pooled_pvalue(ims, ref))
        total = n * spp
        mean = ims.mean(0)
        se = np.sqrt(np.maximum(np.mean(m2, 0) - mean ** 2, 0.0) / (total - 1))
        ok = se > 1e-9
        z = (mean[ok] - ref[ok]) / se[ok]
        pv["chi2"].append(stats.chi2.sf(np.sum(z * z), df=z.size))
        sd = ims.std(0, ddof=1)
        ok = sd > 1e-9
        zq = stats.norm.isf(stats.t.sf((mean[ok] - ref[ok]) / (sd[ok] / np.sqrt(n)), n - 1))
        pv["batch"].append(stats.chi2.sf(np.sum(zq * zq), df=zq.size))
    out = {"seeds": n, "spp": spp, "reps": args.reps, "first": args.first, "seconds": time.perf_counter() - t0}
    for name, p in pv.items():
        p = np.array(p)
        out[name] = {str(a): float(np.mean(p < a)) for a in (0.1, 0.05, 0.01, 0.001)}
        out[name]["ks_uniform"] = float(stats.kstest(p, "uniform").pvalue)
        print(f"{name:7s} rejected at alpha 0.1/0.05/0.01/0.001: "
              + " / ".join(f"{out[name][str(a)]:.3f}" for a in (0.1, 0.05, 0.01, 0.001))
              + f"   KS p {out[name]['ks_uniform']:.2g}")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
