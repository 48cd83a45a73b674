# The evaluation on the realistic vehicle with the paper's back end, Ipopt at 5 Hz: every
# configuration with a planner at the values the tuning search chose on this vehicle, with
# the estimator reading the IMU (0.11); seeds 0-1 (two: the intervals say little), the
# figure-8 lap in 4-13 m/s, the figure-8 in a swinging wind and the ground landing,
# in-class and in moderate Dryden turbulence, with the campaigns' sensor noise. Ratios are
# paired against ml-mpc on the same seed. (vehicle-realistic-ipopt.yaml is the same grid,
# its recorded numbers 0.10's.) These are 0.11's values: 0.12's search chose the planner's
# position weight on RTI (1280), where Ipopt stops at its 40-iteration cap and ml-cbac lost
# the swinging wind (benchmarks/rti_rate.py). On tuning seeds 1000-1001 (the tuning cells,
# ml-mpc with 0.12's other values) Ipopt at 1280 lost the vehicle (objective 0.31 m; 0.26
# with 100 iterations) and 80 and 320 flew 0.0114 and 0.0125 m: 80 is the weight for Ipopt
# when this grid is flown again with 0.12's other values.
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
    params: {k_integral: [24.0, 24.0, 24.0]}
  - name: offset-free
    configuration: offset-free
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac
    configuration: ml-cbac
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac-diff
    configuration: ml-cbac-diff
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc-paper
    configuration: ml-mpc-paper
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc
    configuration: ml-mpc
    changes: {mpc: {position_weight: [80.0, 80.0, 80.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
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
