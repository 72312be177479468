# The pip route: everything lives in .venv, created from the pinned requirements.
# `make demo` and `make test` are the two set-up commands of the README; `make check` is the
# quick tier for development: every test that needs no DDS graph (those marked dds, and the
# linter run, are left out), on two pytest-xdist workers.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv demo test check bench lint clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-test.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip wheel==0.45.1
	$(BIN)/pip install --quiet -r requirements-test.txt
	$(BIN)/pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

demo: venv
	$(BIN)/swingfree demo

# The whole suite in three runs that always all run (the target fails if one does): what
# needs no DDS graph on two workers; the graph tests, a module per worker (at most two graphs
# at a time); then the `solo` graph tests one after another with nothing beside them.
test: venv
	$(BIN)/python -m pytest -q -n 2 -m 'not dds' test; quick=$$?; \
	$(BIN)/python -m pytest -q -n 2 --dist loadscope -m 'dds and not solo' test; graph=$$?; \
	$(BIN)/python -m pytest -q -m 'dds and solo' test; solo=$$?; \
	test $$quick -eq 0 && test $$graph -eq 0 && test $$solo -eq 0

check: venv
	$(BIN)/python -m pytest -q -n 2 -m 'not dds and not linter' test

bench: venv
	$(BIN)/swingfree bench

lint: venv
	$(BIN)/flake8 swingfree_ros test launch

clean:
	rm -rf $(VENV) build install log *.egg-info
