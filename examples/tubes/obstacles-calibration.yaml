# The first calibration of the obstacle course's tube (out/tube-obstacles-v1.npz):
# the full method with RTI at 50 Hz, each run with its own wind (0-12 m/s, any horizontal
# direction) and sensor noise, under the law that generated D_meta. The first 60 seeds fix
# the normalisation s_k, the other 400 are the conformal scores. The runs fly the heuristic
# tube (the calibrated one does not exist yet); obstacles-recalibration.yaml then
# recalibrates on flights flown with this one (the shipped tube).
#
#     drake-mlmpc tube calibrate examples/tubes/obstacles-calibration.yaml
name: tube-obstacles-calibration
output: out/tube-obstacles-calibration.csv
configurations: [ml-mpc-paper]
backend: rti
seeds: {start: 0, count: 460}
scenarios:
  - preset: obstacles
    name: obstacles
    mpc: {tube: heuristic}
    winds: [{speed: [0.0, 12.0], direction: random}]
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube: {delta: 0.05, shape_runs: 60, output: out/tube-obstacles-v1.npz}
