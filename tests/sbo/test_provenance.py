"""sbo.provenance: the versions a result file records."""

from __future__ import annotations

from importlib import metadata

from sbo.provenance import PACKAGES, environment, package_versions
from sbo.result import Result


def test_installed_packages_have_their_version_and_missing_ones_none():
    got = package_versions(["numpy", "no-such-package-xyz"])
    assert got == {"numpy": metadata.version("numpy"), "no-such-package-xyz": None}


def test_environment_names_python_and_every_package():
    env = environment()
    assert set(env) == {"python", "platform", "packages", "kernels"}
    assert tuple(env["packages"]) == PACKAGES
    assert {"torch", "botorch", "gpytorch", "HEBO"} <= set(env["packages"])


def test_results_json_keeps_the_environment_beside_the_result(tmp_path):
    res = Result(nominal=None, best=None, n_evaluations=0, n_initial=0, iterations=0,
                 stop_reason="budget")  # fmt: skip
    path = res.save_json(tmp_path / "results.json", environment())
    assert "environment" in path.read_text()
    assert Result.load_json(path) == res  # provenance is not part of the result
