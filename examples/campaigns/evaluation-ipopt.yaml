# The in-class column of the evaluation on the paper's back end: Ipopt re-planning at 5 Hz.
#
#     drake-mlmpc campaign examples/campaigns/evaluation-ipopt.yaml
name: evaluation-ipopt
output: out/evaluation-ipopt.csv
configurations: [nominal, nominal-pid, offset-free, ml-cbac, ml-mpc-paper, ml-mpc]
reference: ml-mpc
backend: ipopt
seeds: 10
scenarios:
  - preset: figure8
    name: figure8
    duration: 8.0
    winds: [{speed: [4.0, 13.0], direction: random}]
  - preset: landing_ground
    name: landing_ground
    winds: [{speed: [3.0, 6.0], direction: random}]
  - preset: landing_platform
    name: landing_platform
    winds: [{speed: [3.0, 6.0], direction: random}]
truths:
  - {name: in-class}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
