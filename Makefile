# Two commands set everything up on a fresh machine: `make demo` and `make test`.
VENV := .venv
PY := $(VENV)/bin/python
PARASAFE := $(VENV)/bin/parasafe
export MUJOCO_GL ?= egl

.PHONY: demo test bench reproduce clean

$(VENV)/.installed: pyproject.toml
	test -d $(VENV) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,ray]"
	touch $@

demo: $(VENV)/.installed
	$(PARASAFE) demo --out out/demo

test: $(VENV)/.installed
	$(PY) -m pytest -q -n 2 tests

bench: $(VENV)/.installed
	$(PARASAFE) bench --json out/bench.json

reproduce: $(VENV)/.installed
	$(PARASAFE) reproduce --out out/reproduce

clean:
	rm -rf out .pytest_cache
