# A campaign small enough to try the runner in a few seconds:
#
#     drake-mlmpc campaign examples/campaigns/smoke.yaml --workers 2
name: smoke
output: out/smoke.csv
configurations: [nominal, ml-mpc]
backend: rti
seeds: 2
scenarios:
  - {preset: figure8, name: figure8, duration: 2.0}
  - {preset: obstacles, name: obstacles, duration: 2.0}
winds:
  - {speed: [0.0, 12.0], direction: random}
noise: {position_noise: 0.005, velocity_noise: 0.02}
