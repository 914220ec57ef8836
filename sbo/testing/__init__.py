"""Contract test suites for :class:`sbo.Problem` and surrogate implementations (Optuna-style).

Subclass a contract in a test module and provide its fixture::

    from sbo.testing import ProblemContract

    class TestMyProblem(ProblemContract):
        @pytest.fixture
        def problem(self):
            return MyProblem()

Importing this package needs pytest; nothing else in :mod:`sbo` imports it.
"""

from sbo.testing.contracts import ProblemContract, SurrogateContract

__all__ = ["ProblemContract", "SurrogateContract"]
