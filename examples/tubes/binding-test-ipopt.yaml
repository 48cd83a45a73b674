# Held-out flights for the shipped Ipopt tube: 20 new seeds per course (40 runs), flying it.
#
#     drake-mlmpc tube test examples/tubes/binding-test-ipopt.yaml
name: tube-binding-test-ipopt
output: out/tube-binding-test-ipopt.csv
configurations: [ml-mpc]
backend: ipopt
seeds: {start: 7000, count: 20}
scenarios:
  - {preset: pillar, name: pillar, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage, winds: [{speed: [0.0, 12.0], direction: random}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles_ipopt.npz]
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
