# tvc-gym workflow. `make test` and `make demo` create .venv if missing and install the project into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test demo lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	# torch first, pinned: a local CPU wheel on this machine kind (an unpinned torch pulls a CUDA build).
	$(BIN)/python -m pip install torch==2.13.0
	$(BIN)/python -m pip install -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

demo: $(STAMP)
	$(BIN)/python scripts/evaluate.py --suite configs/benchmark/default.yaml \
		--agents pid lqr mpc zero ppo=models/ppo_attitude_track/model.zip \
		--json results/benchmark.json --csv results/benchmark.csv --plots results/plots \
		--rerun results/benchmark.rrd
	$(BIN)/python scripts/evaluate.py --suite configs/benchmark/hover.yaml \
		--agents pid lqr zero ppo_hover=models/ppo_hover_track/model.zip \
		--json results/hover.json --csv results/hover.csv --plots results/plots_hover

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(STAMP)
	$(BIN)/python benchmarks/speed.py

clean:
	rm -rf $(VENV) results .pytest_cache
