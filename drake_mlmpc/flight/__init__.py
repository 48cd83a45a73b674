"""One flight: a configuration built for a scenario, simulated and scored.

- :mod:`~drake_mlmpc.flight.configurations`: the registry of configurations
  (``register(Configuration(...))`` adds one).
- :mod:`~drake_mlmpc.flight.artefacts`: the learned model and metric a flight uses.
- :mod:`~drake_mlmpc.flight.simulation`: ``simulate``, a built diagram flown in Drake's
  ``Simulator``, its logs as a ``RunResult``.
- :mod:`~drake_mlmpc.flight.metrics`: the registry of metrics (each declared once: name,
  unit, meaning, how a campaign aggregates it) and ``run_metrics``.
- :mod:`~drake_mlmpc.flight.runner`: ``build`` and ``fly`` (build, simulate, score).
- :mod:`~drake_mlmpc.flight.datagen`: the flights that make D_meta (and its PX4 logs).
"""
