# The estimator with and without the measured acceleration: the full method (and ml-cbac,
# which cancels the whole estimate) with y from the differenced velocity (the paper's
# eq. D_i_dataset on the state, 10 ms late on this vehicle) and from the IMU and the rotors
# (y = m a_IMU - f, the default where the vehicle has an IMU), on the realistic vehicle
# under the five truths; fresh seeds 0-5, RTI at 50 Hz, each at the evaluation's values
# (0.13: the state predictor on; the velocity variants keep the rest). force_error is the
# estimate's miss of the true force from 2 s on.
#
#     drake-mlmpc campaign examples/campaigns/estimator-measurement.yaml
#     drake-mlmpc summary out/estimator-measurement.csv --reference ml-mpc --pivot force_error rmse ratio
name: estimator-measurement
output: out/estimator-measurement.csv
configurations:
  - name: ml-mpc
    configuration: ml-mpc
    changes: {estimator: {imu_process_noise: 50.0, rate_process_noise: 200.0, rate_time_constant: 0.25}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc-velocity
    configuration: ml-mpc
    changes: {estimator: {measurement: velocity, rate_process_noise: 200.0, rate_time_constant: 0.25}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac
    configuration: ml-cbac
    changes: {estimator: {imu_process_noise: 50.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac-velocity
    configuration: ml-cbac
    changes: {estimator: {measurement: velocity}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
reference: ml-mpc
backend: rti
seeds: 6
scenarios:
  - preset: figure8
    name: figure8
    duration: 8.0
    winds: [{speed: [4.0, 13.0], direction: random}]
  - preset: figure8
    name: figure8-swinging
    duration: 8.0
    winds: [{speed: [6.0, 12.0], direction: random, kind: sinusoid, amplitude: 4.0,
             frequency: 0.4}]
  - preset: landing_ground
    name: landing_ground
    winds: [{speed: [3.0, 6.0], direction: random}]
truths:
  - {name: in-class}
  - {name: aero-shift, truth: {kind: aero-shift}}
  - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
  - name: gusts
    wind:
      choice:
        - {kind: gust, speed_before: {uniform: [0.0, 3.0]}, start_time: {uniform: [1.0, 4.0]},
           duration: {uniform: [1.0, 3.0]}}
        - {kind: sinusoid, amplitude: {uniform: [1.0, 3.0]}, frequency: {uniform: [0.1, 1.0]}}
  - name: mismatch
    true_quadrotor: {mass: {choice: [1.1, 1.2]}, inertia: [0.00984, 0.00984, 0.01788]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
vehicle: realistic
