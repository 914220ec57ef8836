"""Monte Carlo dispersion analysis of an i-load set: ``python -m sbo.montecarlo``.

:mod:`~sbo.landing.montecarlo.summary` (statistics) <- :mod:`sbo.landing.dispersed` (one dispersed
flight as a problem, shared with the robust design) <- :mod:`~sbo.landing.montecarlo.run` (store
and evaluator driver; the flights' keys ``mc/<index>``) <-
:mod:`~sbo.landing.montecarlo.report` and :mod:`~sbo.landing.montecarlo.cli`. This is an application layer
above the twin: it uses the optimiser's store and evaluators (:mod:`sbo.store.store`,
:mod:`sbo.evaluators`), so nothing in :mod:`twin` itself imports it.
"""

__all__: list[str] = []
