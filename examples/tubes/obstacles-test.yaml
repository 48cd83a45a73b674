# Held-out runs for the first calibration's tube (v1), drawn as the calibration runs were
# (winds 0-12 m/s in any horizontal direction, sensor noise, the in-class law) on seeds the
# calibration never used; they fly v1. obstacles-recalibration.yaml then scores these same
# flights to recalibrate (the calibration flew the heuristic tube, these fly v1). `tube test` reports the fraction of
# runs whose error ever left each tube, against the Binomial(400, delta) range.
#
#     drake-mlmpc tube test examples/tubes/obstacles-test.yaml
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
tube:
  files: [out/tube-obstacles-v1.npz, out/tube-obstacles-v1-delta0.1.npz,
          out/tube-obstacles-cov.npz, drake_mlmpc/data/tube_obstacles.npz]
