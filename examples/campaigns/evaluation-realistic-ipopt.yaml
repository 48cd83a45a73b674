# The evaluation on the realistic vehicle (with its state predictor, the default since
# 0.13) with the paper's back end, Ipopt at 5 Hz: every configuration with a planner at the
# values the tuning search chose on this vehicle (the estimators read the IMU with its
# process noise 50, 200 for offset-free and ml-mpc-paper, nominal-pid's integral gain 48,
# ml-mpc's rate-change model), the planner's position weight 80 instead of RTI's 2560: on
# tuning seeds 1000-1001 (the tuning cells, ml-mpc with 0.12's other values) Ipopt at 1280
# lost the vehicle (objective 0.31 m; 0.26 with 100 iterations; it stops at its 40-iteration
# cap) and 80 and 320 flew 0.0114 and 0.0125 m. Seeds 0-1 (two: the intervals say little),
# the figure-8 lap in 4-13 m/s, the figure-8 in a swinging wind and the ground landing,
# in-class and in moderate Dryden turbulence, with the campaigns' sensor noise. Ratios are
# paired against ml-mpc on the same seed. (vehicle-realistic-ipopt.yaml is the same grid,
# its recorded numbers 0.10's.)
#
#     drake-mlmpc campaign examples/campaigns/evaluation-realistic-ipopt.yaml
name: evaluation-realistic-ipopt
output: out/evaluation-realistic-ipopt.csv
# indi and l1 fly the reference, no planner: their runs are the RTI campaign's.
configurations:
  - name: nominal
    configuration: nominal
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}, tracking: {k_position: [36.0, 36.0, 36.0], k_velocity: [12.0, 12.0, 12.0]}}
  - name: nominal-pid
    configuration: nominal-pid
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}, tracking: {k_position: [36.0, 36.0, 36.0], k_velocity: [12.0, 12.0, 12.0]}}
    params: {k_integral: [48.0, 48.0, 48.0]}
  - name: offset-free
    configuration: offset-free
    changes: {estimator: {imu_process_noise: 200.0}, mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac
    configuration: ml-cbac
    changes: {estimator: {imu_process_noise: 50.0}, mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac-diff
    configuration: ml-cbac-diff
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc-paper
    configuration: ml-mpc-paper
    changes: {estimator: {imu_process_noise: 200.0}, mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc
    configuration: ml-mpc
    changes: {estimator: {imu_process_noise: 50.0, rate_process_noise: 200.0, rate_time_constant: 0.25}, mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: indi-mpc
    configuration: indi-mpc
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
    params: {k_d: 10.0, k_p: 25.0}
reference: ml-mpc
backend: ipopt
seeds: 2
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
  - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
vehicle: realistic
