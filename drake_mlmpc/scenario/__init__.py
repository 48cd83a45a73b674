"""A run as data: what is flown, under which truth, from code, presets or files.

- :mod:`~drake_mlmpc.scenario.scenario`: the ``Scenario`` dataclass and its presets
  (``preset(name)``, ``PRESETS``).
- :mod:`~drake_mlmpc.scenario.files`: scenario files (YAML) read and written.
- :mod:`~drake_mlmpc.scenario.truths`: the registry of disturbance truths (the simulated
  world's force law; ``register(Truth(...))`` or a factory's import path adds one).
- :mod:`~drake_mlmpc.scenario.experiments`: the paper's experiments as named lists of
  presets, and the scenarios a ``drake-mlmpc run`` flies.
"""
