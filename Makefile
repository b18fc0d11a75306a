# Set-up and everyday targets. `make demo` and `make test` are the README's two commands;
# `make check` is what CI runs (.ci/run).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test test-fast lint check fuzz clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/sat-replay demo

# The whole suite, slow tests included: two workers (a test file each at a time), then the
# real-time live-link tests on their own, so that no other test takes their core.
PYTEST := $(BIN)/python -m pytest -q -p no:cacheprovider
test: $(STAMP)
	$(PYTEST) -n 2 --dist loadfile -m "not live"
	$(PYTEST) -m live

# The edit loop: everything but the tests marked slow.
test-fast: $(STAMP)
	$(PYTEST) -n 2 --dist loadfile -m "not slow and not live"
	$(PYTEST) -m "live and not slow"

# Lint, format, types, and the generated protobuf modules against their .proto files.
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/python -m tools.gen_protos --check > /dev/null

check: lint test

# The fuzz tests with a larger budget: SAT_REPLAY_FUZZ_EXAMPLES examples of each.
SAT_REPLAY_FUZZ_EXAMPLES ?= 300
fuzz: $(STAMP)
	SAT_REPLAY_FUZZ_EXAMPLES=$(SAT_REPLAY_FUZZ_EXAMPLES) $(BIN)/python -m pytest -q -m fuzz

clean:
	rm -rf $(VENV) build *.egg-info
