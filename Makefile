# Two set-up commands: `make run` and `make test`. Both install what is missing first.
# `make docs` builds the documentation site into docs/_build/html (warnings are errors).
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: install run test test-fast bench lint docs clean

install:
	@bash scripts/install.sh

run: install
	$(VENV)/bin/railvti paper --speed 300 --profile D11 --out $(OUT) --overwrite

# two processes (pytest-xdist), one per core of the 2-core machines the suite is sized
# for; a file's tests stay in one process (its module fixtures are built once)
test: install
	MPLBACKEND=Agg $(PY) -m pytest -q -n 2 --dist loadfile

test-fast: install
	MPLBACKEND=Agg $(PY) -m pytest -q -n 2 --dist loadfile -m "not slow"

bench: install
	$(PY) -m benchmarks

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(PY) scripts/typecheck.py

# the docs extra (Sphinx, numpydoc, myst-parser, furo) is installed on first use
docs: install
	@$(PY) -c "import sphinx, numpydoc, myst_parser, furo" 2>/dev/null || $(PY) -m pip install -q -e ".[docs]"
	$(VENV)/bin/sphinx-build -W --keep-going -b html docs docs/_build/html

clean:
	rm -rf $(OUT) build *.egg-info docs/_build docs/generated
