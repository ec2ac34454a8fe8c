"""Study: do the calibration's 95 % intervals hold the truth 95 % of the time?

The measurements of studies/calibration_data.py (the independent solver's values for a specimen
with EI_x = 0.018, GJ = 0.0025, C_D = 1.05; 52 measurements at psi0 = 0, 45, 75) get fresh
Gaussian noise of their stated std for every seed; each noisy set is calibrated (EI_x, GJ, C_D
from R3's values), and we count how often each parameter's Wald interval, and its
profile-likelihood interval, contains the truth.  A binomial count over n seeds at a true 95 %
has a standard deviation of sqrt(0.95 0.05 / n) (1.5 % at 200 seeds).

    python studies/calibration_coverage.py [--seeds 200] [--workers 2] [--out studies/results/calibration]

Writes coverage.csv (one row per seed and parameter, as each seed finishes; a rerun resumes)
and summary.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread, as the rodnlp command and the tests

import argparse
import math
import multiprocessing as mp
import pathlib

import numpy as np
import pandas as pd

DATA = pathlib.Path(__file__).parents[1] / "tests" / "data" / "calibration_truth.csv"
TRUTH = {"EI_x": 0.018, "GJ": 0.0025, "C_D": 1.05}


def one(seed: int) -> list[dict]:
    import rodnlp
    exact = pd.read_csv(DATA)
    rng = np.random.default_rng(1000 + seed)
    noisy = exact.assign(value=exact.value + rng.standard_normal(len(exact)) * exact["std"])
    res = rodnlp.calibrate("R3", noisy, fit=tuple(TRUTH), profile=True, progress=False)
    out = []
    for r in res.estimates.itertuples():
        t = TRUTH[r.parameter]
        out.append(dict(seed=seed, parameter=r.parameter, value=r.value, truth=t, ci_low=r.ci_low, ci_high=r.ci_high,
                        profile_low=r.profile_low, profile_high=r.profile_high,
                        wald_hit=bool(r.ci_low < t < r.ci_high), profile_hit=bool(r.profile_low < t < r.profile_high),
                        chi2=res.chi2, dof=res.dof, cpu_s=res.stats.cpu_s))
    return out


def run(seeds: int, workers: int, outdir: str) -> pd.DataFrame:
    """Each seed's rows are appended to coverage.csv as it finishes; a rerun skips the seeds
    already there, so an interrupted study loses only the fits in flight."""
    os.makedirs(outdir, exist_ok=True)
    path = os.path.join(outdir, "coverage.csv")
    done = set(pd.read_csv(path).seed) if os.path.exists(path) and os.path.getsize(path) else set()
    todo = [s for s in range(seeds) if s not in done]
    with mp.get_context("spawn").Pool(workers) as pool:
        for i, part in enumerate(pool.imap_unordered(one, todo), 1):
            header = not (os.path.exists(path) and os.path.getsize(path))
            pd.DataFrame(part).to_csv(path, mode="a", header=header, index=False)
            print(f"seed {part[0]['seed']} done ({i}/{len(todo)})", flush=True)
    df = pd.read_csv(path)
    df = df[df.seed < seeds].sort_values(["seed", "parameter"])
    sd = math.sqrt(0.95 * 0.05 / seeds)
    lines = ["# Coverage of the calibration's 95 % intervals\n",
             f"{seeds} noise seeds on the 52 measurements of studies/calibration_data.py (independent solver), "
             "fit EI_x, GJ, C_D from R3's values (`python studies/calibration_coverage.py`). A true 95 % "
             f"interval holds the truth in 95 % +- {100 * sd:.1f} % (one standard deviation) of {seeds} draws.\n",
             "| parameter | Wald | profile likelihood | mean half-width (Wald, relative) |", "|---|---|---|---|"]
    for k, g in df.groupby("parameter", sort=False):
        hw = ((g.ci_high - g.ci_low) / (2 * g.value)).mean()
        lines.append(f"| {k} | {100 * g.wald_hit.mean():.1f} % | {100 * g.profile_hit.mean():.1f} % | {hw:.2e} |")
    chi = df.drop_duplicates("seed")
    lines += ["", f"Mean chi^2 / dof over the seeds: {(chi.chi2 / chi.dof).mean():.3f} (1 when the noise is as stated); "
              f"CPU per fit with profiles: median {chi.cpu_s.median():.1f} s."]
    with open(os.path.join(outdir, "summary.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return df


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="studies/results/calibration")
    a = ap.parse_args()
    run(a.seeds, a.workers, a.out)
