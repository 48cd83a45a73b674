"""The tube: the margin the planner grows obstacles by, and what it guarantees.

- :mod:`~drake_mlmpc.tube.heuristic`: the heuristic tube from the contraction metric and
  the adaptation's covariance (Corollary 2).
- :mod:`~drake_mlmpc.tube.calibrated`: the calibrated tube (split conformal prediction),
  its file, its calibration from scores, and a run's tube metrics.
- :mod:`~drake_mlmpc.tube.scores`: what a flight is scored on (the flown path, the k-step
  errors, the covariance normalisation).
- :mod:`~drake_mlmpc.tube.intervals`: the conformal rank and quantile, and the intervals of
  a miscoverage.
- :mod:`~drake_mlmpc.tube.scope`: a calibrated tube's scope, whether a run lies inside it,
  and which tube a run flies (``MpcParams.tube``).

A tube is flown by every ML-MPC flight, so it sits below :mod:`drake_mlmpc.flight`; it is
calibrated by campaigns of flights, so its calibration campaigns
(``drake-mlmpc tube calibrate|test``) are :mod:`drake_mlmpc.campaign.tube`.
"""
