# The two binding courses flown noise-free with the shipped RTI tube asked for by name
# (tube: auto would fly the heuristic tube: the tube's scope has the campaigns' sensor
# noise). Its flown_error is the score without noise:
#
#     drake-mlmpc run binding --config ml-mpc --scenario examples/scenarios/binding_calibrated.yaml
- {preset: pillar, mpc: {backend: rti, period: 0.02, tube: calibrated}}
- {preset: passage, mpc: {backend: rti, period: 0.02, tube: calibrated}}
