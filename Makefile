# tvc-gym workflow. `make test` and `make demo` create .venv if missing and install the project into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test test-gymnasium test-rllib demo lint bench clean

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

# RLlib (docs/clients.md) pins gymnasium 1.2.2, so it gets an overlay of its own, like the range
# above: ray[rllib] and what it needs beyond this project's packages, --no-deps, in .venv/rllib
# (the set `pip install --dry-run 'ray[rllib]' gymnasium==1.2.2 -e .` resolves to).
RLLIB_OVERLAY := ray==2.61.0 gymnasium==1.2.2 click==8.5.1 dm_tree==0.1.10 jsonschema==4.26.0 \
	jsonschema-specifications==2025.9.1 lz4==4.4.5 msgpack==1.2.4 ormsgpack==1.13.1 pandas==3.1.2 \
	referencing==0.37.0 rpds-py==2026.9.1 tensorboardX==2.6.5 wrapt==2.5.2

test-rllib: $(STAMP)
	test -d $(VENV)/rllib || $(BIN)/python -m pip install --quiet --no-deps \
		--target $(VENV)/rllib $(RLLIB_OVERLAY)
	TVC_GYM_REQUIRE_RLLIB=1 PYTHONPATH=$(VENV)/rllib $(BIN)/python -m pytest -q \
		-p no:cacheprovider tests/training/test_clients.py -k rllib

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
