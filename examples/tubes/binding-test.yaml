# Held-out flights for the shipped tube, drawn as its calibration's on new seeds (200 per
# course, 400 in all), flying it (tube: auto: inside its scope). binding-heuristic.yaml
# flies the first 100 seeds of each course with the heuristic tube, for the comparison.
#
#     drake-mlmpc tube test examples/tubes/binding-test.yaml
name: tube-binding-test
output: out/tube-binding-test.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 5000, count: 200}
scenarios:
  - {preset: pillar, name: pillar, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage, winds: [{speed: [0.0, 12.0], direction: random}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz]
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
