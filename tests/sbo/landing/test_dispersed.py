"""The one dispersed-flight problem (:mod:`sbo.landing.dispersed`) in its two configurations:
identities pinned to what stores hold, pickling, argument checks, the plan cache, and a light
import."""

from __future__ import annotations

import hashlib
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sbo.landing import LANDING_FAILURE_STATUSES, LANDING_OUTPUTS, LandingProblem
from sbo.landing.dispersed import (
    MAX_INDEX,
    MONTECARLO,
    ROBUST_MEMBER,
    DispersedFlight,
    draw_names,
)
from sbo.store.fingerprint import canonical_json, fingerprint_of

alip = pytest.importorskip("alip")
twin = pytest.importorskip("twin")
from twin.dispersions import Dispersions  # noqa: E402
from twin.runway import Runway  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def member():
    return DispersedFlight.robust_member(LandingProblem(), Dispersions.default("light"), 3, 5)


@pytest.fixture(scope="module")
def montecarlo():
    ref = alip.solve(alip.ILoads.nominal())
    d = Dispersions.default("moderate")
    return DispersedFlight.montecarlo(ref, twin.Vehicle(), d, 7, 10, Runway())


def _fingerprint_hash(problem) -> str:
    return hashlib.sha256(canonical_json(fingerprint_of(problem), "fp").encode()).hexdigest()[:16]


def test_the_robust_member_keeps_its_identity(member):
    assert member.problem_id == ROBUST_MEMBER == "landing-dispersed-flight"
    assert member.input_names == (*alip.ILoads.names(), "draw_index")
    assert member.bounds[-1].tolist() == [0.0, 4.0]
    assert member.output_names == LANDING_OUTPUTS
    assert member.failure_statuses == LANDING_FAILURE_STATUSES
    # the fingerprint of the class it replaces (sbo.landing.robust.DispersedFlight at 49e1127)
    assert _fingerprint_hash(member) == "626af7fe7881ec6c"


def test_the_montecarlo_flight_keeps_its_identity(montecarlo):
    from sbo.landing.montecarlo.summary import OUTPUTS

    assert montecarlo.problem_id == MONTECARLO == "twin-montecarlo"
    assert montecarlo.input_names == ("index", *draw_names())
    assert montecarlo.bounds[0].tolist() == [0.0, float(MAX_INDEX)]
    assert montecarlo.output_names == OUTPUTS
    assert montecarlo.failure_statuses == (
        *("no_touchdown", "crashed", "undershoot", "overrun", "off_side"),
        *("undershoot", "overrun", "off_side"),
    )
    # the fingerprint of the class it replaces (sbo.landing.montecarlo DispersedLanding at
    # 49e1127) was f389ef71456c1d8c; issue 21 added the navigation errors' 21 draw names to its
    # input names (with their bounds) and the runway outputs (bounces, derotation, rollout) to
    # its outputs (91045e6dc18184c5), issue 22 the headwind forecast error (the last draw name),
    # so a store of any older layout is a different problem
    assert _fingerprint_hash(montecarlo) == "96276a67040450ce"
    v = montecarlo.vector(3)
    assert v[0] == 3.0 and len(v) == len(montecarlo.input_names)
    draw = montecarlo.dispersions.draw(7, 3)
    assert v[1:] == tuple(float(draw.values[k]) for k in draw_names())


def test_pickling_keeps_the_configuration(member, montecarlo):
    for problem in (member, montecarlo):
        back = pickle.loads(pickle.dumps(problem))
        assert back.problem_id == problem.problem_id and repr(back) == repr(problem)
        assert back.input_names == problem.input_names
        assert np.array_equal(back.bounds, problem.bounds)
        assert back.failure_statuses == problem.failure_statuses
    assert pickle.loads(pickle.dumps(montecarlo)).vector(4) == montecarlo.vector(4)


def test_arguments_of_the_other_configuration_are_refused(montecarlo):
    d = Dispersions.none()
    with pytest.raises(ValueError, match="expected"):
        DispersedFlight("landing", d, 0, 1, base=LandingProblem())
    with pytest.raises(ValueError, match="give base only"):
        DispersedFlight(ROBUST_MEMBER, d, 0, 1, base=LandingProblem(), runway=Runway())
    with pytest.raises(ValueError, match="give reference or schedule, vehicle and runway"):
        DispersedFlight(MONTECARLO, d, 0, 1, reference=montecarlo.reference)
    with pytest.raises(TypeError, match="vector"):
        DispersedFlight.robust_member(LandingProblem(), d, 0, 1).vector(0)


class _Infeasible:
    """A still-air problem whose i-loads ALIP cannot plan (counts the plans)."""

    input_names = ("a",)
    bounds = np.array([[0.0, 1.0]])
    vehicle = None

    def __init__(self):
        self.plans = 0

    def plan(self, x):
        self.plans += 1
        raise alip.InfeasibleILoads("no_junction", "no junction")


def test_an_infeasible_plan_is_an_outcome_and_planned_once_per_iloads():
    base = _Infeasible()
    flight = DispersedFlight.robust_member(base, Dispersions.none(), 0, 3)
    outs = [flight.evaluate(np.array([0.5, float(j)])) for j in range(3)]
    assert [o.status for o in outs] == ["infeasible"] * 3
    assert outs[0].reason == "no_junction: no junction"
    assert base.plans == 1  # the same i-loads reuse the plan
    flight.evaluate(np.array([0.25, 0.0]))
    assert base.plans == 2


def test_importing_the_landing_application_loads_no_simulator():
    """``sbo.landing`` reads the aero keys from :mod:`twin.vehicle` (the one ``--aero`` parser),
    but importing it starts neither JSBSim nor casadi: that happens on the first flight."""
    code = (
        "import sys, sbo.landing, sbo.landing.dispersed; "
        "print([m for m in ('jsbsim', 'casadi', 'alip') if m in sys.modules])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.strip() == "[]"


def test_a_touchdown_crash_keeps_its_touchdown_outputs(montecarlo, monkeypatch):
    """A crash at touchdown (sink above the limit) never lowers the nose gear: its runway outputs
    are NaN, its touchdown outputs are stored with its status; a crash before touchdown and an
    ``ok`` flight with NaN outputs store none."""
    from sbo.landing.montecarlo.summary import OUTPUTS, TOUCHDOWN_OUTPUTS

    values = (10.5, 195.0, 195.0, 2000.0, 0.0, 2.9, 9.0)
    touchdown = dict(zip(TOUCHDOWN_OUTPUTS, values, strict=True))
    crash = twin.Touchdown("crashed", "sink rate 10.5 ft/s", **touchdown)
    monkeypatch.setattr(montecarlo, "_touchdown", lambda *a: crash)
    out = montecarlo.evaluate(np.array(montecarlo.vector(0)))
    assert out.status == "crashed" and out.y is not None
    y = dict(zip(OUTPUTS, out.y, strict=True))
    assert y["sink_rate_fps"] == 10.5 and np.isnan(y["rollout_ft"])
    early = twin.Touchdown("crashed", "nose gear touched down first")
    monkeypatch.setattr(montecarlo, "_touchdown", lambda *a: early)
    assert montecarlo.evaluate(np.array(montecarlo.vector(0))).y is None
    stuck = twin.Touchdown("ok", "", **touchdown)  # nose never down: no rollout
    monkeypatch.setattr(montecarlo, "_touchdown", lambda *a: stuck)
    out = montecarlo.evaluate(np.array(montecarlo.vector(0)))
    assert out.status == "diverged" and out.y is None
