"""scripts/studies.py flags, the RESULTS.md splice and the agreement verdicts."""

import importlib.util
from pathlib import Path

import pytest

from sbo.landing.studies.compare import agreement_rows
from sbo.landing.studies.report import BEGIN, END, splice

ROOT = Path(__file__).resolve().parents[4]


def _script():
    spec = importlib.util.spec_from_file_location("studies_script", ROOT / "scripts" / "studies.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--only", "datasize,nope"], "--only: unknown analyses nope"),
        (["--workers", "0"], "--workers must be >= 1, got 0"),
        (["--problem", "moon"], "invalid choice: 'moon'"),
    ],
)
def test_bad_flags_exit_2_naming_the_field(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        _script().main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_defaults_and_render_only(tmp_path, capsys):
    mod = _script()
    args = mod.parse([])
    assert args.out == ROOT / "docs" / "figures" / "studies"
    assert args.results == ROOT / "docs" / "RESULTS.md" and args.workers == 2
    smoke = mod.parse(["--smoke"])
    assert smoke.results is None and smoke.out == ROOT / "runs" / "studies-smoke"
    md = tmp_path / "R.md"
    md.write_text("# keep me\n")
    assert mod.main(["--render-only", "--out", str(tmp_path), "--results", str(md)]) == 0
    text = md.read_text()
    assert text.startswith("# keep me\n") and BEGIN in text and END in text
    assert (tmp_path / "studies.md").exists()


def test_splice_replaces_only_its_section(tmp_path):
    md = tmp_path / "R.md"
    md.write_text("head\n")
    splice(md, f"{BEGIN}\none\n{END}\n")
    md.write_text(md.read_text() + "tail\n")
    splice(md, f"{BEGIN}\ntwo\n{END}\n")
    text = md.read_text()
    assert text.count(BEGIN) == 1 and "one" not in text and "two" in text
    assert text.startswith("head\n") and text.endswith("tail\n")


def _docs(**data):
    return {k: {"data": v} for k, v in data.items()}


def test_verdicts_follow_the_numbers():
    def size(knee):
        summary = [{"n_train": n, "total": 1.0 / n} for n in (50, 400, 1600)]
        return {"summary": summary, "knee": knee}

    rows = agreement_rows(_docs(datasize=size(400.0)))
    assert rows[0]["verdict"] == "agrees" and "knee at 400" in rows[0]["ours"]
    assert agreement_rows(_docs(datasize=size(50.0)))[0]["verdict"] == "differs"

    def sens(top):
        return {"ranking": top, "model_free_ranking": top}

    assert (
        agreement_rows(_docs(sensitivity=sens(["r_flare_ft", "v_land_keas"])))[0]["verdict"]
        == "agrees"
    )
    assert (
        agreement_rows(_docs(sensitivity=sens(["v_land_keas", "sigma_ft"])))[0]["verdict"]
        == "partly"
    )
    assert (
        agreement_rows(_docs(sensitivity=sens(["x_aim_ft", "sigma_ft"])))[0]["verdict"] == "differs"
    )
    rows = [{"row": "nominal", "loss": 2.0}, {"row": "optimised", "loss": 0.5}]
    t1 = agreement_rows(_docs(table1={"rows": rows, "reduction": 0.75}))[0]
    assert t1["verdict"] == "agrees" and "75 % lower" in t1["ours"]
