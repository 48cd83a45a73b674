# Two entry points: `make demo` (the paper's comparison on the shipped model) and
# `make test`. Each creates .venv when missing and installs with constraints.txt (the
# `bench` extra brings CasADi, the peer of benchmarks/peers.py, which the tests check).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: demo test test-fast bench benchmark docs model metric tube tube-eval flight-logs clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test,bench,docs,onnx]'
	touch $(STAMP)

# The paper's comparison on the realistic vehicle (the default), then on the ideal one.
demo: $(STAMP)
	$(PY) -m drake_mlmpc.cli run figure8 --config all --json $(OUT)/figure8.json \
		--html $(OUT)/figure8.html --plots $(OUT)
	$(PY) -m drake_mlmpc.cli run figure8 --config all --vehicle ideal --quiet \
		--json $(OUT)/figure8-ideal.json

test: $(STAMP)
	$(PY) -m pytest -q tests

# The suite without the closed-loop flights of several seconds (marked slow).
test-fast: $(STAMP)
	$(PY) -m pytest -q -m "not slow" tests

bench: benchmark

# Speed side by side in one run (about 17 min): the closed loop against RotorPy's SE3 loop
# (peer_loop.py), the planner's QP by OSQP, the condensed QP and other solvers on the same
# instances (qp_solvers.py), the 100 Hz path per system and the closed loop against the
# revision $(BEFORE) (before_after.py), the reliability campaign's runs per minute against
# it (campaign_throughput.py, 40 runs a tree), the planner's back ends against CasADi's
# solvers on the same instances (peers.py), where a Drake Ipopt solve spends its time and
# what was tried (ipopt_evaluation.py), the closed loop's real-time factors, integration
# error and time split (closed_loop.py), then the planner, learning and CBAC timings.
# BEFORE: the revision to compare with (default: 0.8.0's last; needs the git history).
BEFORE ?= 6bc11dc
benchmark: $(STAMP)
	$(PY) benchmarks/peer_loop.py
	$(PY) benchmarks/qp_solvers.py
	$(PY) benchmarks/before_after.py --before $(BEFORE)
	$(PY) benchmarks/campaign_throughput.py --before $(BEFORE)
	$(PY) benchmarks/peers.py
	$(PY) benchmarks/ipopt_evaluation.py
	$(PY) benchmarks/closed_loop.py
	$(PY) benchmarks/planner_benchmark.py --no-closed-loop
	$(PY) benchmarks/learning_benchmark.py --train
	$(PY) benchmarks/cbac_benchmark.py

# The documentation site in out/site (the generated pages first; --strict: a warning fails).
# Not --quiet: mkdocs 1.6 counts only the warnings it shows, so --quiet --strict passes them.
docs: $(STAMP)
	$(PY) docs/generate.py
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict

# Regenerates the disturbance model shipped in the package (D_meta, then DAIML with four
# training seeds, keeping the phi with the lowest held-out MSE against y; about 2.5 min).
# Deterministic: the same file to the bit on one machine (tests/test_learning.py checks
# that today's code gives the shipped weights).
model: $(STAMP)
	$(PY) -m drake_mlmpc.cli train --restarts 4 --output drake_mlmpc/data/disturbance_model.npz

# Regenerates the contraction metric shipped in the package (Problem 1, about 30 s).
metric: $(STAMP)
	$(PY) -m drake_mlmpc.cli ccm --output drake_mlmpc/data/contraction_metric.npz

# Recalibrates the tubes shipped in the package and tests them on held-out flights (about
# 110 min on 2 cores; every step resumes). The RTI tube: a fixed point on the binding
# courses (100-run steps, then 400 runs flying the last margin), 400 held-out flights
# flying it, 200 of them flown again with the heuristic tube; the Ipopt 5 Hz tube likewise
# on 40 + 40.
# `make tube-eval`: every course, and the shifts the calibration did not include.
tube: $(STAMP)
	$(PY) -m drake_mlmpc.cli tube calibrate examples/tubes/binding-calibration.yaml
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/binding-test.yaml
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/binding-heuristic.yaml
	$(PY) -m drake_mlmpc.cli tube calibrate examples/tubes/binding-calibration-ipopt.yaml
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/binding-test-ipopt.yaml

tube-eval: $(STAMP)
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/courses.yaml
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/binding-shift.yaml

# The flight-log round trip (about 45 min on 2 cores): D_meta's conditions written as PX4
# logs and read back (residual RMSE against the known force, three noise levels), phi
# trained on the logs, then flown against the shipped phi and offset-free on the
# evaluation's courses, paired on the same seeds.
flight-logs: $(STAMP)
	$(PY) examples/flight_logs.py --out $(OUT)/flight-logs
	$(PY) -m drake_mlmpc.cli campaign examples/campaigns/flight-logs.yaml

clean:
	rm -rf $(OUT) .pytest_cache
