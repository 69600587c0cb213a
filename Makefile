# Two set-up commands: `make run` and `make test`. Both install what is missing first.
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: install run test test-fast bench lint clean

install:
	@bash scripts/install.sh

run: install
	$(VENV)/bin/railvti paper --speed 300 --profile D11 --out $(OUT) --overwrite

test: install
	MPLBACKEND=Agg $(PY) -m pytest -q

test-fast: install
	MPLBACKEND=Agg $(PY) -m pytest -q -m "not slow"

bench: install
	$(PY) -m benchmarks

lint: install
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(OUT) build *.egg-info
