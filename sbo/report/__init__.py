"""The run report: ``report.md`` and a self-contained ``report.html``, refreshed while a run goes
on.

:mod:`~sbo.report.text` (words and tables), :mod:`~sbo.report.html` (the page, atomic writes),
:mod:`~sbo.report.figures` (PNG + CSV) <- :mod:`~sbo.report.run_report` (``write_report``) <-
:mod:`~sbo.report.live` (:class:`~sbo.report.live.LiveReport`). The package imports nothing
itself.
"""
