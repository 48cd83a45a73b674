"""The planner: Problem 2 and the ways of solving it.

- :mod:`~drake_mlmpc.planner.problem`: Problem 2 as a MathematicalProgram built once
  (``MpcProblem``), solved by Drake's Ipopt.
- :mod:`~drake_mlmpc.planner.sqp`: the Gauss-Newton SQP and its real-time iteration, with
  the QPs (OSQP, Drake's, the condensed QP on DAQP).
- :mod:`~drake_mlmpc.planner.backends`: the registry of back ends (``register(Backend(...))``
  adds one) and ``with_backend``, a scenario flown on one.
"""
