# The obstacle course as the paper flies it (12 m/s crosswind along +y) by the full method
# with the heuristic tube, the first k-step calibrated tube (v1, "-calibrated") and the
# shipped one-margin tube (score: within, "-within"), 100 seeds each (sensor noise on).
#
#     drake-mlmpc tube test examples/tubes/course.yaml
name: tube-course
output: out/tube-course.csv
configurations: [ml-mpc-paper]
backend: rti
seeds: {start: 4000, count: 100}
scenarios:
  - {preset: obstacles, name: course-heuristic, mpc: {tube: heuristic}}
  - {preset: obstacles, name: course-calibrated,
     mpc: {tube: calibrated, tube_file: out/tube-obstacles-v1.npz}}
  - {preset: obstacles, name: course-within,
     mpc: {tube: calibrated}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz, drake_mlmpc/data/tube_obstacles_horizon.npz,
          out/tube-obstacles-v1.npz]
