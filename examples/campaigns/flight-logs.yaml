# phi learned from PX4 flight logs against the shipped phi, on the evaluation's courses.
# `make flight-logs` flies D_meta's conditions in simulation, writes each as a PX4 ULog
# (D_meta's sensor noise, a 10 ms estimator lag), reads them back with `dataset ulog`,
# trains phi on them with `train --dataset --restarts 3` (out/flight-logs/model.npz: of
# three training seeds, the phi with the lowest held-out MSE against the measured y), then
# flies this:
# the shipped model's ml-mpc, the log-trained model's ml-mpc and offset-free side by side on
# the same seeds (same wind, truth draw and noise), paired against the shipped ml-mpc; and,
# for the spread that DAIML's own randomness leaves, the other two restarts on the logs
# (each trained once), and phi trained on the simulator's own D_meta (the shipped model's
# data) with training seeds 0 (today's `make model`), 1 and 2.
#
#     drake-mlmpc campaign examples/campaigns/flight-logs.yaml
name: flight-logs
output: out/flight-logs.csv
configurations:
  - offset-free
  - ml-mpc
  - {name: ml-mpc-logs, configuration: ml-mpc, model: ../../out/flight-logs/model.npz}
  - {name: ml-mpc-logs-seed0, configuration: ml-mpc, model: ../../out/flight-logs/model-logs-seed0.npz}
  - {name: ml-mpc-logs-seed1, configuration: ml-mpc, model: ../../out/flight-logs/model-logs-seed1.npz}
  - {name: ml-mpc-own-seed0, configuration: ml-mpc, model: ../../out/flight-logs/model-own-seed0.npz}
  - {name: ml-mpc-own-seed1, configuration: ml-mpc, model: ../../out/flight-logs/model-own-seed1.npz}
  - {name: ml-mpc-own-seed2, configuration: ml-mpc, model: ../../out/flight-logs/model-own-seed2.npz}
reference: ml-mpc
backend: rti
seeds: 12
scenarios:
  - preset: figure8
    name: figure8
    duration: 8.0
    winds: [{speed: [4.0, 13.0], direction: random}]
  - preset: landing_ground
    name: landing_ground
    winds: [{speed: [3.0, 6.0], direction: random}]
  - preset: landing_platform
    name: landing_platform
    winds: [{speed: [3.0, 6.0], direction: random}]
truths:
  - {name: in-class}
  - {name: aero-shift, truth: {kind: aero-shift}}
  - {name: dryden, truth: {kind: dryden, turbulence: {choice: [light, moderate]}}}
  - name: gusts
    wind:
      choice:
        - {kind: gust, speed_before: {uniform: [0.0, 3.0]}, start_time: {uniform: [1.0, 4.0]},
           duration: {uniform: [1.0, 3.0]}}
        - {kind: sinusoid, amplitude: {uniform: [1.0, 3.0]}, frequency: {uniform: [0.1, 1.0]}}
  - name: mismatch
    true_quadrotor: {mass: {choice: [1.1, 1.2]}, inertia: [0.00984, 0.00984, 0.01788]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
