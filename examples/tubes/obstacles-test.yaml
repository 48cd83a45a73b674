# Held-out runs for the obstacle course's tube, drawn as the calibration runs were (winds
# 0-12 m/s in any horizontal direction, sensor noise, the in-class law) on seeds the
# calibration never used; they fly the calibrated tube. `tube test` reports the fraction of
# runs whose error ever left each tube, against the Binomial(400, delta) range.
#
#     drake-mlmpc tube test examples/tubes/obstacles-test.yaml
name: tube-obstacles-test
output: out/tube-obstacles-test.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 1000, count: 400}
scenarios:
  - preset: obstacles
    name: obstacles
    mpc: {tube: calibrated}
    winds: [{speed: [0.0, 12.0], direction: random}]
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz, out/tube-obstacles-delta0.1.npz,
          out/tube-obstacles-cov.npz]
