# The two commands of the README: `make serve` and `make test`.
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: install serve test lint bench

install:
	@bash scripts/install.sh

serve: install
	$(VENV)/bin/safestep serve

test: install
	@bash scripts/install-browser.sh
	@bash scripts/test.sh

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: install
	$(PY) -m bench.teacher_roundtrip
