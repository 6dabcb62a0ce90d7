# The two commands a newcomer needs are `make run` and `make test` (see README.md).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test install lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

# Browser assets (web): the partial Plotly bundle is copied from the npm registry's package into
# static/vendor (gitignored, never a CDN); axe-core stays in node_modules for the a11y test.
ASSETS := static/vendor/plotly-basic.min.js

$(ASSETS): package.json package-lock.json
	npm ci --no-audit --no-fund --loglevel=error
	mkdir -p static/vendor
	cp node_modules/plotly.js-basic-dist-min/plotly-basic.min.js $(ASSETS)

install: $(STAMP) $(ASSETS)

run: install
	$(BIN)/shiplab serve

test: install
	$(BIN)/python -m pytest

lint: install
	$(BIN)/ruff check app simcore tests bench
	$(BIN)/mypy simcore

bench: install
	for f in bench/bench_*.py; do $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) var
