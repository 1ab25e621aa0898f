# The two commands: `make demo` runs the main job, `make test` passes the tests.
# Both need only python3 on the machine: they make .venv and install the package into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: install demo test bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/scorbot-drake press --scenario paper
	$(BIN)/scorbot-drake slide --scenario paper

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/contact_study.py

clean:
	rm -rf $(VENV) build *.egg-info scorbot_drake.egg-info
