# The first 100 held-out seeds of each binding course (binding-test.yaml's, the same winds
# and noise) flown with the heuristic tube: the comparison on the same flights.
#
#     drake-mlmpc tube test examples/tubes/binding-heuristic.yaml
name: tube-binding-heuristic
output: out/tube-binding-heuristic.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 5000, count: 100}
scenarios:
  - {preset: pillar, name: pillar-heuristic, mpc: {tube: heuristic},
     winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage-heuristic, mpc: {tube: heuristic},
     winds: [{speed: [0.0, 12.0], direction: random}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz]
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
