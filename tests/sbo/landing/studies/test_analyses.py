"""Every analysis on the analytic stand-in with the smoke budget: files, sane numbers, resume."""

import json
import re

import numpy as np
import pytest

from sbo.config import SearchConfig, TrainConfig
from sbo.landing.studies import ANALYSES, StudyConfig, analytic_problems, run_studies
from sbo.landing.studies.report import BEGIN, END
from sbo.store.store import Store


def _tiny() -> StudyConfig:
    """The smoke budget with shorter training (the analytic problem learns fast)."""
    cfg = StudyConfig.smoke()
    loop = cfg.loop.replace(
        train=TrainConfig(max_epochs=30, patience=6), search=SearchConfig(starts=6, steps=20)
    )
    return cfg.replace(loop=loop, epochs=20)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("studies")
    results = root / "RESULTS.md"
    results.write_text("# Results\n\nhand-written part\n")
    info = run_studies(
        _tiny(),
        analytic_problems(),
        root / "out",
        root / "store.sqlite",
        command="pytest",
        results=results,
    )
    docs = {n: json.loads((root / "out" / f"{n}.json").read_text()) for n in ANALYSES}
    return root, info, docs


def test_every_analysis_writes_png_json_csv(study):
    root, info, docs = study
    out = root / "out"
    assert info["complete"] and set(info["walls_s"]) == set(ANALYSES)
    for name in ANALYSES:
        assert (out / f"{name}.png").stat().st_size > 5000, name
        assert (out / f"{name}.csv").exists(), name
        src = docs[name]["source"]
        assert re.fullmatch(r"[0-9a-f]{40}", src["commit"]) and src["command"] == "pytest"
    assert json.loads((out / "run.json").read_text())["wall_s"] > 0


def test_numbers_are_sane(study):
    _, _, docs = study
    d = {k: v["data"] for k, v in docs.items()}
    names = analytic_problems().still.input_names
    shares = d["data"]["shares"]["design"]
    assert sum(shares["shares"].values()) == pytest.approx(1.0)
    assert 0 < shares["counts"]["crashed"] < shares["n"]  # the failing region is hit
    assert [s["n_train"] for s in d["datasize"]["summary"]] == [10, 20, 40]
    assert all(0 < s["total"] < 2 for s in d["datasize"]["summary"])
    assert min(d["accuracy"]["metrics"]["r"]) > 0.4  # predicted vs actual, held out
    clf = d["accuracy"]["classifier"]
    assert clf["fitted"] and clf["accuracy"] > clf["base_rate"] - 0.05
    assert d["epochs"]["product_kept_epoch"] <= d["epochs"]["product_stop_epoch"]
    assert sorted(d["sensitivity"]["ranking"]) == sorted(names)
    assert sorted(d["sensitivity"]["model_free_ranking"]) == sorted(names)
    # the failing region is u_0 > 0.8: the first input decides feasibility
    assert d["sensitivity"]["feasibility_ranking"][0] == names[0]
    land = d["landscape"]
    assert land["inputs"] == d["sensitivity"]["ranking"][:2]
    assert land["measured_min"] >= 0 and np.asarray(land["measured"]).shape == (3, 3)
    assert d["paths"]["inside_bounds"] and d["paths"]["winner_measured"] >= 0


def test_tables(study):
    _, _, docs = study
    t1 = {r["row"]: r for r in docs["table1"]["data"]["rows"]}
    assert t1["optimised"]["loss"] <= t1["nominal"]["loss"]
    assert t1["target"]["sink_rate_fps"] == 2.0
    assert docs["table1"]["data"]["reused_flights"] == 40  # the design was not flown twice
    t2 = docs["table2"]["data"]
    rows = {r["row"]: r for r in t2["rows"]}
    assert rows["new (from scratch)"]["loss"] <= rows["nominal"]["loss"]
    # a warm start flies the previous optimum first: it can only improve on it
    assert rows["new (warm start, points)"]["loss"] <= rows["previous"]["loss"] + 1e-12
    scratch = t2["scratch"]
    assert scratch["to_common"] is not None and scratch["to_common"] >= scratch["n_initial"] + 1
    assert [h["iteration"] for h in docs["history"]["data"]["runs"]["table1"]["history"]] == [0, 1]


def test_results_md_keeps_the_rest(study):
    root, _, _ = study
    text = (root / "RESULTS.md").read_text()
    assert text.startswith("# Results\n\nhand-written part\n")
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    assert "Agreement with the paper" in text and "](out/datasize.png)" in text


def test_rerun_resumes_from_the_store(study):
    root, _, docs = study
    with Store(root / "store.sqlite", run_id="table2-scratch", create=False) as s:
        before = s.digest()
    info = run_studies(
        _tiny(),
        analytic_problems(),
        root / "out",
        root / "store.sqlite",
        only=["table1", "table2"],
        command="pytest",
    )
    assert not info["complete"] and set(info["walls_s"]) == {"table1", "table2"}
    with Store(root / "store.sqlite", run_id="table2-scratch", create=False) as s:
        assert s.digest() == before  # nothing flown again
    again = json.loads((root / "out" / "table2.json").read_text())["data"]
    assert again["rows"] == docs["table2"]["data"]["rows"]
