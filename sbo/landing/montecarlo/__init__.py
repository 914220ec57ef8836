"""Monte Carlo dispersion analysis of an i-load set: ``python -m sbo.montecarlo``.

:mod:`~sbo.landing.montecarlo.summary` (statistics) <- :mod:`~sbo.landing.montecarlo.problem` (one dispersed
flight as a problem) <- :mod:`~sbo.landing.montecarlo.run` (store and evaluator driver) <-
:mod:`~sbo.landing.montecarlo.report` and :mod:`~sbo.landing.montecarlo.cli`. This is an application layer
above the twin: it uses the optimiser's store and evaluators (:mod:`sbo.store.store`,
:mod:`sbo.evaluators`), so nothing in :mod:`twin` itself imports it.
"""

__all__: list[str] = []
