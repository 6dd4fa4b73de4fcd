# tvc-gym workflow. `make test` and `make demo` create .venv if missing and install the project into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test test-gymnasium demo lint bench clean

# The gymnasium range pyproject.toml claims: `make test` runs the newest that resolves; these run
# the env, wrapper, client and SB3-adapter tests again with the lowest supported gymnasium and the
# one RLlib pins, each a --no-deps install in .venv/gymnasium-V put in front by PYTHONPATH.
GYMNASIUM_RANGE := 1.1.0 1.2.2
CLIENT_TESTS := tests/envs/test_clients.py tests/envs/test_api.py tests/envs/test_determinism.py \
	tests/envs/test_replay.py tests/training/test_sb3_vecenv.py tests/training/test_clients.py

$(STAMP): pyproject.toml setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	# torch first, pinned: a local CPU wheel on this machine kind (an unpinned torch pulls a CUDA build).
	$(BIN)/python -m pip install torch==2.13.0
	$(BIN)/python -m pip install -e '.[dev,export]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

test-gymnasium: $(STAMP)
	set -e; for v in $(GYMNASIUM_RANGE); do \
		test -d $(VENV)/gymnasium-$$v || $(BIN)/python -m pip install --quiet --no-deps \
			--target $(VENV)/gymnasium-$$v gymnasium==$$v; \
		PYTHONPATH=$(VENV)/gymnasium-$$v $(BIN)/python -c \
			"import gymnasium; assert gymnasium.__version__ == '$$v', gymnasium.__version__"; \
		echo "gymnasium $$v:"; \
		PYTHONPATH=$(VENV)/gymnasium-$$v $(BIN)/python -m pytest -q -p no:cacheprovider \
			$(CLIENT_TESTS); \
	done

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
