# What the controller below the ML-MPC should cancel: the variants side by side on the
# figure-8 and the ground landing (in-class, the campaigns' sensor noise), RTI at 50 Hz,
# on tuning seeds (1000 on; the evaluation flies 0-19). Ratios are paired against
# ml-mpc-paper, the paper's configuration 3.
#
#     drake-mlmpc campaign examples/campaigns/cancellation-rti.yaml
name: cancellation-rti
output: out/cancellation-rti.csv
configurations:
  # Nominal plan, the CBAC cancelling the whole phi(x) a_hat through the thrust vector.
  - ml-cbac
  # ML plan, Theorem 1's B^dagger (phi(x) - phi(x_d)) a_hat.
  - ml-mpc-paper
  # ML plan, the residual phi(x) a_hat(t) - phi(x_d) a_plan through B^dagger.
  - {name: residual-pinv, configuration: ml-mpc, changes: {cbac: {through: pseudoinverse}}}
  # ML plan, the same residual through the thrust vector (the shipped ml-mpc).
  - ml-mpc
  # ML plan, (phi(x) - phi(x_d)) a_hat(t) through the thrust vector.
  - {name: difference-thrust, configuration: ml-mpc-paper, changes: {cbac: {through: thrust}}}
reference: ml-mpc-paper
backend: rti
seeds: {start: 1000, count: 8}
scenarios:
  - preset: figure8
    name: figure8
    duration: 8.0
    winds: [{speed: [4.0, 13.0], direction: random}]
  - preset: landing_ground
    name: landing_ground
    winds: [{speed: [3.0, 6.0], direction: random}]
truths:
  - {name: in-class}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
