# The calibrated tube under conditions its calibration did not include (no guarantee holds
# here): moderate Dryden turbulence on the mean wind, and a 1 - cos gust, 30 seeds each.
#
#     drake-mlmpc tube test examples/tubes/obstacles-shift.yaml
name: tube-obstacles-shift
output: out/tube-obstacles-shift.csv
configurations: [ml-mpc-paper]
backend: rti
seeds: {start: 2000, count: 30}
scenarios:
  - preset: obstacles
    name: obstacles
    mpc: {tube: calibrated}
    winds: [{speed: [0.0, 12.0], direction: random}]
truths:
  - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
  - name: gust
    wind: {kind: gust, speed_before: {uniform: [0.0, 3.0]}, start_time: {uniform: [1.0, 4.0]},
           duration: {uniform: [1.0, 3.0]}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz, out/tube-obstacles-within-delta0.1.npz,
          drake_mlmpc/data/tube_obstacles_horizon.npz, out/tube-obstacles-horizon-delta0.1.npz]
