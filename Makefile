# pantowind: set-up, tests, lint, benchmarks. Everything runs inside .venv (created by `make install`).
PYTHON ?= python3.11
VENV   ?= .venv
BIN     = $(VENV)/bin
JOBS   ?= 2

.PHONY: install test lint bench smoke validate clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

install: $(BIN)/python
	$(BIN)/python -m pip install -e '.[test,reference]'

test:
	$(BIN)/python -m ruff check pantowind tests benchmarks
	$(BIN)/python -m pytest -q -n $(JOBS)

lint:
	$(BIN)/python -m ruff check pantowind tests benchmarks

bench:
	$(BIN)/python benchmarks/run_all.py

smoke:
	rm -rf runs/smoke
	$(BIN)/pantowind run campaigns/smoke.toml --out runs/smoke
	$(BIN)/pantowind report runs/smoke --pdf runs/smoke/report.pdf --csv runs/smoke/jobs.csv --summary-csv runs/smoke/summary.csv
	rm -rf runs/smoke-variants
	$(BIN)/pantowind run campaigns/smoke-variants.toml --out runs/smoke-variants
	$(BIN)/pantowind report runs/smoke-variants --pdf runs/smoke-variants/report.pdf --csv runs/smoke-variants/jobs.csv --summary-csv runs/smoke-variants/summary.csv
	rm -rf runs/smoke-sequential
	$(BIN)/pantowind run campaigns/smoke-sequential.toml --out runs/smoke-sequential
	$(BIN)/pantowind status runs/smoke-sequential
	$(BIN)/pantowind report runs/smoke-sequential --pdf runs/smoke-sequential/report.pdf --csv runs/smoke-sequential/jobs.csv --summary-csv runs/smoke-sequential/summary.csv

validate:
	mkdir -p runs
	$(BIN)/pantowind validate chengdu-chongqing --save runs/cc-validation.h5 --json runs/cc-validation.json

clean:
	rm -rf runs build *.egg-info .pytest_cache
