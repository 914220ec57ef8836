"""Same seed and inputs -> bit-identical stores and results, serial or with workers."""

from __future__ import annotations

import pytest
from clirun import FAST, OPTIMIZE, records, results, run

pytestmark = pytest.mark.timeout(600)

ARGS = ["--problem", "landing-like", "--initial", "8", "--iterations", "3", "--seed", "11", *FAST]


def content(store):
    """Every stored field but ``seq`` (completion order differs with workers), by key."""
    return sorted(r[1:] for r in records(store))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("det")
    outs = {}
    for name, extra in (("serial", []), ("workers", ["--workers", "2"])):
        outs[name] = tmp / name
        res = run([*OPTIMIZE, *ARGS, "--out", str(outs[name]), *extra])
        assert res.returncode == 0, res.stderr[-3000:]
    return outs


def test_serial_run_is_complete(runs):
    # serial bit-identity (including seq order) across processes is also checked by every
    # kill/resume test against its uninterrupted reference
    assert len(records(runs["serial"] / "store.sqlite")) == 1 + 8 + 3


def test_workers_give_the_same_store_content_and_result(runs):
    a, w = runs["serial"], runs["workers"]
    assert content(a / "store.sqlite") == content(w / "store.sqlite")
    assert results(a) == results(w)


def test_store_digest_is_backend_independent(runs):
    from sbo.store.store import Store

    digests = set()
    for out in runs.values():
        with Store(out / "store.sqlite", create=False) as s:
            digests.add(s.digest())
    assert len(digests) == 1
