# Held-out runs for the shipped tube (the one-margin tube, calibrated on
# obstacles-calibration.yaml's runs), drawn as before on new seeds, flying it; the k-step
# tubes are scored on the same flights.
#
#     drake-mlmpc tube test examples/tubes/obstacles-test-final.yaml
name: tube-obstacles-test-final
output: out/tube-obstacles-test-final.csv
configurations: [ml-mpc-paper]
backend: rti
seeds: {start: 5000, count: 400}
scenarios:
  - preset: obstacles
    name: obstacles
    mpc: {tube: calibrated}
    winds: [{speed: [0.0, 12.0], direction: random}]
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz, out/tube-obstacles-within-delta0.1.npz,
          drake_mlmpc/data/tube_obstacles_horizon.npz, out/tube-obstacles-horizon-delta0.1.npz,
          out/tube-obstacles-v1.npz]
