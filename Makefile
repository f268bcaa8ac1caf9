# Two commands set everything up on a fresh machine: `make demo` and `make test`.
VENV := .venv
PY := $(VENV)/bin/python
PARASAFE := $(VENV)/bin/parasafe
export MUJOCO_GL ?= egl

.PHONY: demo test lint bench reproduce clean cpp-test

# the compiled core's sources: a change rebuilds it (incrementally, in build/)
CORE_SOURCES := CMakeLists.txt $(shell find src/core -type f 2>/dev/null)
# the build requirements of pyproject.toml, installed into the venv so that rebuilds are incremental
BUILD_REQUIRES = $(shell python3 -c "import tomllib; print(' '.join(repr(r) for r in tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires']))")

# the package alone (what `make demo` needs), with the compiled core built from src/core
$(VENV)/.installed: pyproject.toml $(CORE_SOURCES)
	test -d $(VENV) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q $(BUILD_REQUIRES)
	$(PY) -m pip install -q --no-build-isolation -e .
	touch $@

# the package with what the test suite runs: pytest, Hypothesis, the linters (ruff, import-linter,
# mypy and its stubs) and Ray (its backend test)
$(VENV)/.installed-test: pyproject.toml $(VENV)/.installed
	$(PY) -m pip install -q -e ".[test,ray]"
	touch $@

demo: $(VENV)/.installed
	$(PARASAFE) demo --out out/demo

lint: $(VENV)/.installed-test
	$(VENV)/bin/ruff check src tests scripts
	$(VENV)/bin/ruff format --check src tests scripts
	cd src && ../$(VENV)/bin/lint-imports --no-cache ../pyproject.toml
	$(VENV)/bin/mypy src/parasafe

test: lint
	$(PY) -m pytest -q -n 2 --dist loadgroup -m "not wall_clock" tests
	$(PY) -m pytest -q -m wall_clock tests  # alone: a busy second core makes wall-clock runs miss deadlines

# the C++ tests of the core (src/core/tests/*.cpp), built against the same sources
cpp-test: $(VENV)/.installed
	cmake -G Ninja -S . -B build/cpp-tests -DPARASAFE_CPP_TESTS=ON -DPARASAFE_PYTHON_MODULE=OFF \
		-DPython_EXECUTABLE=$(abspath $(PY)) -DCMAKE_BUILD_TYPE=Release > /dev/null
	cmake --build build/cpp-tests
	for t in build/cpp-tests/test_*; do $$t src/parasafe/data/classifier/weights.bin || exit 1; done  # the weights: test_reaction_no_heap

bench: $(VENV)/.installed
	$(PARASAFE) bench --json out/bench.json

reproduce: $(VENV)/.installed
	$(PARASAFE) reproduce --out out/reproduce

clean:
	rm -rf out .pytest_cache
