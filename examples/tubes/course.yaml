# The obstacle course as the paper flies it (12 m/s crosswind along +y) by the full method
# with the heuristic tube, the calibrated tube and the one-margin calibrated tube (score:
# within), 100 seeds each (sensor noise on).
#
#     drake-mlmpc tube test examples/tubes/course.yaml
name: tube-course
output: out/tube-course.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 4000, count: 100}
scenarios:
  - {preset: obstacles, name: course-heuristic, mpc: {tube: heuristic}}
  - {preset: obstacles, name: course-calibrated, mpc: {tube: calibrated}}
  - {preset: obstacles, name: course-within,
     mpc: {tube: calibrated, tube_file: drake_mlmpc/data/tube_obstacles_within.npz}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz, drake_mlmpc/data/tube_obstacles_within.npz]
