# Two commands from a fresh machine (needs only python3 >= 3.10):
#   make run    -- set up .venv, compile the engine (once) and reproduce the paper (results/paper/)
#   make test   -- set up .venv, lint, and run the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# pytest-xdist workers for `make test` (CI has 2 cores; `make test WORKERS=0` runs in one process).
# --dist loadfile keeps each test file on one worker, so its module fixtures run once; with
# --no-loadscope-reorder the files are handed out in collection order, where tests/conftest.py
# puts the slow files first (SLOW_FIRST, which also says why each is slow and stays).
WORKERS ?= 2
PYTEST  := $(BIN)/python -m pytest -n $(WORKERS) --dist loadfile --no-loadscope-reorder

.PHONY: run test test-fixtures-elsewhere lint bench clean setup

setup: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/rovtrack compile
	$(BIN)/rovtrack reproduce --out results/paper

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(PYTEST)

# The tests against stored numbers (`-m fixture`) once more, with the generated code changed:
# numba compiling for a generic x86-64 (no AVX, no FMA) into an empty cache, and glibc's libm
# without its FMA variants of sin, cos, exp. A comparison exact only on the machine that stored
# the numbers fails here on that machine too (on this project's 2-core EPYC the libm change
# moves the NDO-STDSMC chattering by 2.7e-4; docs/engine.md, "What is reproducible, and
# where"). .ci/run runs it after `make test`. BLAS (OPENBLAS_*) is left as the machine sets it.
test-fixtures-elsewhere: $(STAMP)
	cache="$$(mktemp -d)" && trap 'rm -rf "$$cache"' EXIT && \
	NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR="$$cache" \
	GLIBC_TUNABLES="$${GLIBC_TUNABLES:+$$GLIBC_TUNABLES:}glibc.cpu.hwcaps=-AVX2,-FMA" \
	$(PYTEST) -m fixture -p no:cacheprovider

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_engine.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache
