"""Accuracy of the chance-constraint estimators (sbo.problems.chance) on an analytic problem.

A member's output is ``y = mu + s * e`` with ``e`` standard normal (``gauss``) or a standardised
Gumbel variable (``gumbel``: right-skewed, so the normal tail underestimates P(y > L)); the
requirement is ``y <= L`` at 99.865 %, so the margin is ``L - y``. For each true reliability
index ``z_true`` (``L = mu + z_true * s`` for ``gauss``; for ``gumbel`` the same L, and the true
P is the Gumbel tail in closed form, checked by a 100,000-draw brute-force Monte Carlo), R
replications of N members each are estimated. Printed: the true P, the brute-force P, and per
estimator the median estimated normalised margin, its RMSE against the true one, and the share
of replications that call the constraint met.

    python scripts/chance_accuracy.py --reps 2000 --seed 0
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.stats import gumbel_r, norm

from sbo.problems.chance import estimate, normalised_margin

LEVEL = 0.99865
G_MEAN, G_STD = float(gumbel_r.mean()), float(gumbel_r.std())


def draws(dist: str, rng: np.random.Generator, shape) -> np.ndarray:
    """Standardised member noise (mean 0, std 1)."""
    if dist == "gauss":
        return rng.standard_normal(shape)
    return (rng.gumbel(size=shape) - G_MEAN) / G_STD


def true_p(dist: str, z: float) -> float:
    """P(e > z) in closed form."""
    return float(norm.sf(z)) if dist == "gauss" else float(gumbel_r.sf(z * G_STD + G_MEAN))


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--reps", type=int, default=2000)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    rng = np.random.default_rng(args.seed)
    head = "| noise | N | z_true | P true | P brute force (1e5) | estimator | median margin | true margin | RMSE | share called met | truly met |"
    print(head)
    print("|" + "---|" * 11)
    for dist in ("gauss", "gumbel"):
        for n in (16, 64, 256):
            for z in (2.0, 2.5, 3.0, 3.5, 4.0):
                pt = true_p(dist, z)
                bf = float(np.mean(draws(dist, rng, 100_000) > z))
                truth = normalised_margin(pt, LEVEL)
                margins = z - draws(dist, rng, (args.reps, n))  # L - y in units of s
                for est in ("normal", "beta"):
                    g = np.array([estimate(est, [row], LEVEL).margin for row in margins])
                    rmse = math.sqrt(float(np.mean((g - truth) ** 2)))
                    print(
                        f"| {dist} | {n} | {z} | {pt:.3g} | {bf:.3g} | {est} | "
                        f"{np.median(g):.2f} | {truth:.2f} | {rmse:.2f} | "
                        f"{np.mean(g >= 0):.3f} | {'yes' if pt <= 1 - LEVEL else 'no'} |"
                    )


if __name__ == "__main__":
    main()
