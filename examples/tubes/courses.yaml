# Every obstacle course, 25 seeds each, as the full method ships (tube: auto: the calibrated
# tube on the binding courses it was calibrated for, the heuristic one on the others, which
# the run's tube_note says) and with the calibrated tube asked for by name everywhere (on
# the obstacle course and the gap: outside its scope, no guarantee). The seeds and winds are
# those of the body-contact comparison with 0.6's code in docs/tube.md.
#
#     drake-mlmpc tube test examples/tubes/courses.yaml
name: tube-courses
output: out/tube-courses.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 9000, count: 25}
scenarios:
  - {preset: obstacles, name: obstacles, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: gap, name: gap, winds: [{speed: [4.0, 10.0]}]}
  - {preset: pillar, name: pillar, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: obstacles, name: obstacles-calibrated, mpc: {tube: calibrated},
     winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: gap, name: gap-calibrated, mpc: {tube: calibrated}, winds: [{speed: [4.0, 10.0]}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz]
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
