# Two commands for a fresh clone: `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: run test bench lint clean

$(STAMP): requirements.txt requirements-dev.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $(STAMP)

run: $(STAMP)
	$(PY) app.py

test: $(STAMP)
	$(PY) -m pytest --headless -q $(PYTEST_ARGS)

bench: $(STAMP)
	$(PY) -m wgc bench

lint: $(STAMP)
	$(VENV)/bin/hadolint --failure-threshold warning Dockerfile

clean:
	rm -rf $(VENV) .pytest_cache
