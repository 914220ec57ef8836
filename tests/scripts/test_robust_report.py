"""docs/robust.md's surrogate-target conclusion is written from the measured rows."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "robust_report.py"
spec = importlib.util.spec_from_file_location("robust_report", SCRIPT)
report = importlib.util.module_from_spec(spec)
spec.loader.exec_module(report)


def _doc(loss: tuple[float, float], stats: tuple[float, float]) -> dict:
    """Two loop seeds per target: (best robust loss, held-out CVaR 90 %)."""
    rows = []
    for target, (best, held) in (("loss", loss), ("stats", stats)):
        for seed in (0, 1):
            rows.append(
                {
                    "target": target,
                    "seed": seed,
                    "best_robust_loss": best,
                    "initial_best_loss": 7.0,
                    "heldout": {"cvar90": held},
                }
            )
    return {"surrogate_comparison": rows, "budget": {"compare_n": 8}}


def test_the_choice_follows_the_measurement():
    both_loss = report._choice(_doc(loss=(5.0, 8.0), stats=(6.0, 9.0)))[0]
    assert "`loss` stays the default: it is ahead on both" in both_loss
    both_stats = report._choice(_doc(loss=(6.0, 11.0), stats=(5.0, 8.7)))[0]
    assert "`stats` is ahead on both here" in both_stats and "ahead on both." not in both_stats
    split = report._choice(_doc(loss=(5.0, 11.0), stats=(6.0, 8.7)))[0]
    assert "The two disagree" in split and "`loss` stays the default" in split
    assert report._choice({"surrogate_comparison": []}) == [
        "Choice: `loss` is the default (the comparison was not run)."
    ]
