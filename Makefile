# Two entry points: `make demo` (the paper's comparison on the shipped model) and
# `make test`. Each creates .venv when missing and installs with constraints.txt.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: demo test test-fast bench benchmark model metric tube clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test]'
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

benchmark: $(STAMP)
	$(PY) benchmarks/planner_benchmark.py
	$(PY) benchmarks/learning_benchmark.py --train
	$(PY) benchmarks/cbac_benchmark.py

# Regenerates the disturbance model shipped in the package (D_meta + DAIML, about a minute).
model: $(STAMP)
	$(PY) -m drake_mlmpc.cli train --output drake_mlmpc/data/disturbance_model.npz

# Regenerates the contraction metric shipped in the package (Problem 1, about 30 s).
metric: $(STAMP)
	$(PY) -m drake_mlmpc.cli ccm --output drake_mlmpc/data/contraction_metric.npz

# Recalibrates the obstacle course's tube shipped in the package (460 flights, about
# 25 min on 2 cores; rerunning resumes) and tests it on 400 held-out flights.
tube: $(STAMP)
	$(PY) -m drake_mlmpc.cli tube calibrate examples/tubes/obstacles-calibration.yaml
	$(PY) -m drake_mlmpc.cli tube calibrate examples/tubes/obstacles-calibration.yaml \
		--delta 0.1 --output $(OUT)/tube-obstacles-delta0.1.npz
	$(PY) -m drake_mlmpc.cli tube calibrate examples/tubes/obstacles-calibration.yaml \
		--normalisation covariance --output $(OUT)/tube-obstacles-cov.npz
	$(PY) -m drake_mlmpc.cli tube test examples/tubes/obstacles-test.yaml

clean:
	rm -rf $(OUT) .pytest_cache
