# Neural-Fly's figure-8 (O'Connell et al., Science Robotics 2022; the trajectory of its
# public data, github.com/aerorobotics/neural-fly: x = 1.25 sin t, z = 0.75 sin 2t about a
# centre 2.15 m up, one lap in 2 pi s, up to 1.95 m/s) at its wind tunnel's speeds (0,
# 4.2, 8.5 and 12.1 m/s, normal to the figure's plane as the tunnel's fan wall blows), scored
# by its metric: the mean position error after the first 10 s (here two laps after them).
# Every configuration at the evaluation's values, the realistic vehicle (with its state
# predictor, the default since 0.13), RTI at 50 Hz, the
# campaigns' sensor noise; in-class (the law that generated D_meta: in distribution) and
# Dryden turbulence on the mean wind (out of class). Our simulation, not their vehicle:
# `python benchmarks/neural_fly.py` prints the table beside Neural-Fly's real flights.
#
#     drake-mlmpc campaign examples/campaigns/neural-fly.yaml
#     drake-mlmpc summary out/neural-fly.csv --pivot settled_error ratio
name: neural-fly
output: out/neural-fly.csv
configurations:
  - name: nominal
    configuration: nominal
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}, tracking: {k_position: [36.0, 36.0, 36.0], k_velocity: [12.0, 12.0, 12.0]}}
  - name: nominal-pid
    configuration: nominal-pid
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}, tracking: {k_position: [36.0, 36.0, 36.0], k_velocity: [12.0, 12.0, 12.0]}}
    params: {k_integral: [48.0, 48.0, 48.0]}
  - name: offset-free
    configuration: offset-free
    changes: {estimator: {imu_process_noise: 200.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac
    configuration: ml-cbac
    changes: {estimator: {imu_process_noise: 50.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac-diff
    configuration: ml-cbac-diff
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc-paper
    configuration: ml-mpc-paper
    changes: {estimator: {imu_process_noise: 200.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc
    configuration: ml-mpc
    changes: {estimator: {imu_process_noise: 50.0, rate_process_noise: 200.0, rate_time_constant: 0.25}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: indi
    configuration: indi
    params: {k_d: 14.0, k_p: 49.0}
  - name: indi-mpc
    configuration: indi-mpc
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: l1
    configuration: l1
    params: {cutoff: 0.7}
reference: ml-mpc
backend: rti
seeds: 3
scenarios:
  - &neural-fly
    preset: figure8
    name: nf-wind0
    duration: 22.6
    reference: {centre: [0.0, 0.0, 2.15], amplitude_x: 1.25, amplitude_z: 0.75,
                period: 6.283185307179586}
    winds: [{speed: 0.0, direction: [0.0, 1.0, 0.0]}]
  - {<<: *neural-fly, name: nf-wind4.2, winds: [{speed: 4.2, direction: [0.0, 1.0, 0.0]}]}
  - {<<: *neural-fly, name: nf-wind8.5, winds: [{speed: 8.5, direction: [0.0, 1.0, 0.0]}]}
  - {<<: *neural-fly, name: nf-wind12.1, winds: [{speed: 12.1, direction: [0.0, 1.0, 0.0]}]}
truths:
  - {name: in-class}
  - {name: dryden, truth: {kind: dryden, turbulence: light}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
vehicle: realistic
