# The gap course (a 0.6 m gap between two cylinders, the wind across it, 4-10 m/s) flown by
# the full method with the heuristic tube, the first k-step calibrated tube (v1,
# "-calibrated") and the shipped one-margin tube (score: within, "-within"), 100 seeds each,
# sensor noise on. The calibrated tube was calibrated on the obstacle course: here it is out of its
# calibration's distribution, and `tube test` reports how far its coverage holds.
#
#     drake-mlmpc tube test examples/tubes/gap.yaml
name: tube-gap
output: out/tube-gap.csv
configurations: [ml-mpc-paper]
backend: rti
seeds: {start: 3000, count: 100}
scenarios:
  - {preset: gap, name: gap-heuristic, mpc: {tube: heuristic}, winds: [{speed: [4.0, 10.0]}]}
  - {preset: gap, name: gap-calibrated, winds: [{speed: [4.0, 10.0]}],
     mpc: {tube: calibrated, tube_file: out/tube-obstacles-v1.npz}}
  - {preset: gap, name: gap-within, winds: [{speed: [4.0, 10.0]}],
     mpc: {tube: calibrated}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz, drake_mlmpc/data/tube_obstacles_horizon.npz,
          out/tube-obstacles-v1.npz]
