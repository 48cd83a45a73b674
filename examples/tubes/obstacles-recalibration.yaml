# The shipped k-step tube (drake_mlmpc/data/tube_obstacles_horizon.npz): the first calibration's flights
# flew the heuristic tube, whose wide far margins make the planner re-route more than it
# does under the calibrated tube, so v1 over-covers on flights that fly it. This scores the
# 400 held-out flights of obstacles-test.yaml, which flew v1, keeping v1's normalisation
# (from its 60 shape runs): every one of them is a calibration score.
#
#     drake-mlmpc tube calibrate examples/tubes/obstacles-recalibration.yaml
name: tube-obstacles-test
output: out/tube-obstacles-test.csv
configurations: [ml-mpc-paper]
backend: rti
seeds: {start: 1000, count: 400}
scenarios:
  - preset: obstacles
    name: obstacles
    mpc: {tube: calibrated, tube_file: out/tube-obstacles-v1.npz}
    winds: [{speed: [0.0, 12.0], direction: random}]
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube: {delta: 0.05, shape_from: out/tube-obstacles-v1.npz, output: drake_mlmpc/data/tube_obstacles_horizon.npz}
