"""Monte Carlo dispersion analysis of an i-load set: ``python -m twin.montecarlo``.

:mod:`~twin.montecarlo.summary` (statistics) <- :mod:`~twin.montecarlo.problem` (one dispersed
flight as a problem) <- :mod:`~twin.montecarlo.run` (store and evaluator driver) <-
:mod:`~twin.montecarlo.report` and :mod:`~twin.montecarlo.cli`. This is an application layer
above the twin: it uses the optimiser's store and evaluators (:mod:`sbo.store`,
:mod:`sbo.evaluators`), so nothing in :mod:`twin` itself imports it.
"""

__all__: list[str] = []
