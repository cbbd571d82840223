# formcheck: every install goes into .venv, made here.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test bench validate clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/formcheck demo --out demo-output --force

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

bench: $(STAMP)
	$(BIN)/python -m formcheck.bench --out docs/benchmarks.md

validate: $(STAMP)
	$(BIN)/formcheck validate --out validate-output --force

clean:
	rm -rf $(VENV) demo-output bench-output validate-output
