"""Where the methods look next: the batch gradient search of the surrogate's inputs, the
ensemble's acquisition and its multi-start optimisation, and the trust region.

:mod:`~sbo.search.input_search` (:class:`~sbo.search.input_search.InputSearch`, Sobol starts),
:mod:`~sbo.search.acquisition`, :mod:`~sbo.search.trust_region`. The package imports nothing
itself.
"""
