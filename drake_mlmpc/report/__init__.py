"""Results for people: tables, files, plots and replays of flights.

- :mod:`~drake_mlmpc.report.tables`: the run table and the results JSON.
- :mod:`~drake_mlmpc.report.timeseries`: every logged signal with its units (npz, CSV).
- :mod:`~drake_mlmpc.report.plots`: the PNG plots; :mod:`~drake_mlmpc.report.replay`: the
  standalone Meshcat replay.
- :mod:`~drake_mlmpc.report.comparison`: the paper's comparison (``drake-mlmpc run``).
- :mod:`~drake_mlmpc.report.glossary`: what every table's columns mean.
- :mod:`~drake_mlmpc.report.timing`: the timing tables of ``drake-mlmpc benchmark``.
"""
