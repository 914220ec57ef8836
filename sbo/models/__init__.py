"""What the methods learn from the data: the MLP surrogate, the ensemble, the feasibility
classifier and the Optuna tuning of the surrogate's hyper-parameters.

:mod:`~sbo.models.surrogate` <- :mod:`~sbo.models.ensemble`, :mod:`~sbo.models.feasibility`,
:mod:`~sbo.models.tuning`. The package imports nothing itself (torch loads on first use of a
module).
"""
