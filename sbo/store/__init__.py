"""Durable storage of a run's evaluations: SQLite store, records, keys, fingerprints, export.

:mod:`~sbo.store.errors` (what a store failure is) <- :mod:`~sbo.store.keys` (which evaluation
a key names) <- :mod:`~sbo.store.records` (one stored evaluation) <- :mod:`~sbo.store.sqlite`,
:mod:`~sbo.store.locking`, :mod:`~sbo.store.runs`, :mod:`~sbo.store.fingerprint` <-
:mod:`~sbo.store.store` (:class:`~sbo.store.store.Store`) <- :mod:`~sbo.store.export`.
The package imports nothing itself; ``sbo.Store`` is the public name.
"""
