# Two entry points: `make demo` (the paper's comparison on the shipped model) and
# `make test`. Each creates .venv when missing and installs with constraints.txt (the
# `bench` extra brings CasADi, the peer of benchmarks/peers.py, which the tests check).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: demo test test-fast bench benchmark docs model metric tube tube-eval clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test,bench,docs]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m drake_mlmpc.cli run figure8 --config all --json $(OUT)/figure8.json \
		--html $(OUT)/figure8.html --plots $(OUT)

test: $(STAMP)
	$(PY) -m pytest -q tests

# The suite without the closed-loop flights of several seconds (marked slow).
test-fast: $(STAMP)
	$(PY) -m pytest -q -m "not slow" tests

bench: benchmark

# Speed side by side in one run (about 10 min): the planner's back ends against CasADi's
# solvers on the same instances (peers.py), where a Drake Ipopt solve spends its time and
# what was tried (ipopt_evaluation.py), the closed loop's real-time factors, integration
# error and time split (closed_loop.py), then the planner, learning and CBAC timings.
benchmark: $(STAMP)
	$(PY) benchmarks/peers.py
	$(PY) benchmarks/ipopt_evaluation.py
	$(PY) benchmarks/closed_loop.py
	$(PY) benchmarks/planner_benchmark.py --no-closed-loop
	$(PY) benchmarks/learning_benchmark.py --train
	$(PY) benchmarks/cbac_benchmark.py

# The documentation site in out/site (the generated pages first; --strict: a warning fails).
docs: $(STAMP)
	$(PY) docs/generate.py
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict --quiet

# Regenerates the disturbance model shipped in the package (D_meta + DAIML, about a minute).
model: $(STAMP)
	$(PY) -m drake_mlmpc.cli train --output drake_mlmpc/data/disturbance_model.npz

# Regenerates the contraction metric shipped in the package (Problem 1, about 30 s).
metric: $(STAMP)
	$(PY) -m drake_mlmpc.cli ccm --output drake_mlmpc/data/contraction_metric.npz

# Recalibrates the obstacle course's tubes shipped in the package and tests them on held-out
# flights (1260 flights, about 75 min on 2 cores; every step resumes): from 460 flights that
# fly the heuristic tube, the one-margin tube (the default) and the k-step tube v1; v1 tested
# on 400 held-out flights that fly it, and recalibrated on them (the shipped k-step tube);
# the default tested on 400 more that fly it. `make tube-eval`: the courses and the shifts.
TUBE_CAL := examples/tubes/obstacles-calibration.yaml
TUBE_RECAL := examples/tubes/obstacles-recalibration.yaml
tube: $(STAMP)
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_CAL)
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_CAL) --delta 0.1 \
		--output $(OUT)/tube-obstacles-v1-delta0.1.npz
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_CAL) --normalisation covariance \
		--output $(OUT)/tube-obstacles-cov.npz
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_CAL) --score within \
		--output drake_mlmpc/data/tube_obstacles.npz
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_CAL) --score within --delta 0.1 \
		--output $(OUT)/tube-obstacles-within-delta0.1.npz
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/obstacles-test.yaml
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_RECAL)
	$(PY) -m drake_mlmpc.cli tube calibrate $(TUBE_RECAL) --delta 0.1 \
		--output $(OUT)/tube-obstacles-horizon-delta0.1.npz
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/obstacles-test-final.yaml

tube-eval: $(STAMP)
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/obstacles-shift.yaml
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/course.yaml
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/gap.yaml

clean:
	rm -rf $(OUT) .pytest_cache
