"""The foundations every wing may use; none of them knows a quadrotor.

- :mod:`~drake_mlmpc.core.registry`: the ``Registry`` every named list is (configurations,
  back ends, truths, metrics, flight-log formats).
- :mod:`~drake_mlmpc.core.files`: output files checked and written atomically, model files
  (``.npz`` with JSON metadata, read without pickle) and the one loader of shipped files.
- :mod:`~drake_mlmpc.core.progress`: progress bars on a terminal, plain lines elsewhere.
- :mod:`~drake_mlmpc.core.moved`: the names that moved, kept as deprecated aliases.
"""
