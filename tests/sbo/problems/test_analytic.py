"""Problem contract for the analytic problems and the landing problem; their known optima."""

import numpy as np
import pytest

from sbo.landing.standin import STANDINS, LandingLike, get_problem
from sbo.problems.analytic import PROBLEMS
from sbo.testing import ProblemContract


@pytest.mark.parametrize("name", sorted({**STANDINS, **PROBLEMS}))
class TestAnalyticContract(ProblemContract):
    @pytest.fixture
    def problem(self, name):
        return get_problem(name)


@pytest.mark.parametrize("name", ["landing-like", "quadratic", "branin", "rosenbrock"])
def test_known_optimum_has_optimal_loss(name):
    p = get_problem(name)
    out = p.evaluate(p.optimum)
    assert out.ok
    assert p.default_objective()(np.array(out.y)) == pytest.approx(p.optimal_loss, abs=1e-5)
    assert np.all(p.optimum >= p.bounds[:, 0]) and np.all(p.optimum <= p.bounds[:, 1])


def test_landing_like_nominal_is_clearly_off_target():
    p = LandingLike()
    assert p.default_objective()(np.array(p.evaluate(p.nominal).y)) > 0.5


def test_failing_and_nan_variants():
    f, n = get_problem("landing-like-failing"), get_problem("landing-like-nan")
    hi = f.bounds[:, 1].copy()
    assert f.evaluate(hi).status == "crashed"
    lo = n.bounds.mean(axis=1)
    lo[1] = n.bounds[1, 0]
    assert n.evaluate(lo).status == "diverged"


def test_unknown_problem():
    with pytest.raises(ValueError, match="unknown analytic problem"):
        get_problem("nope")


class TestLandingContract(ProblemContract):
    @pytest.fixture
    def problem(self):
        from sbo.landing import LandingProblem

        return LandingProblem()

    def test_names_and_nominal(self, problem):
        from alip import ILoads

        assert problem.input_names == ILoads.names()
        assert problem.output_names == ("sink_rate_fps", "horizontal_velocity_kt", "downrange_ft")
        np.testing.assert_array_equal(problem.nominal, ILoads.nominal().to_vector())

    def test_nominal_outcome(self, problem):
        out = problem.evaluate(problem.nominal)
        assert out.ok, (out.status, out.reason)
        sink, speed, downrange = out.y
        assert 0.5 < sink < 9.6  # positive down, below the structural limit
        assert 180.0 < speed < 210.0  # kt, near the 195 KEAS landing speed
        assert 1000.0 < downrange < 4500.0  # ft, in the touchdown zone

    def test_infeasible_iloads_become_infeasible(self, problem):
        from alip import ILoads, InfeasibleILoads, solve

        rng = np.random.default_rng(0)
        for _ in range(200):  # find a point ALIP refuses, if the box has one
            x = problem.bounds[:, 0] + rng.random(len(problem.bounds)) * np.ptp(problem.bounds, 1)
            try:
                solve(ILoads.from_vector(x))
            except InfeasibleILoads as exc:
                out = problem.evaluate(x)
                assert out.status == "infeasible" and str(exc) in out.reason
                return
        pytest.fail("no infeasible point in 200 samples: the box is documented as ~30 % infeasible")


def test_parse_aero():
    from sbo.landing import parse_aero

    assert parse_aero("drag=1.11,lift=0.99,pitch_moment=1.13") == {
        "drag": 1.11,
        "lift": 0.99,
        "pitch_moment": 1.13,
    }
    for bad, msg in [
        ("drag", "key=value"),
        ("yaw=1", "unknown"),
        ("drag=x", "not a number"),
        ("lift=-1", "positive"),
        ("", "at least one"),
    ]:
        with pytest.raises(ValueError, match=msg):
            parse_aero(bad)


def test_parse_aero_is_the_twins():
    import sbo.landing
    import sbo.landing.spec
    import twin.vehicle

    assert sbo.landing.parse_aero is sbo.landing.spec.parse_aero is twin.vehicle.parse_aero
    assert sbo.landing.AERO_KEYS is twin.vehicle.AERO_KEYS
