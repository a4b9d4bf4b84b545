# Two commands on a fresh machine:
#   make demo   installs everything and runs the whole attack on the synthetic default
#   make test   installs everything and runs the test suite
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= runs/demo

.PHONY: install demo test test-slow bench lint clean

$(BIN)/semba: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(BIN)/semba

install: $(BIN)/semba

demo: install
	$(BIN)/semba demo --out $(OUT)

test: install
	$(BIN)/python -m pytest -q -n auto --dist loadgroup  # one worker per core; a test file stays on one

test-slow: install
	$(BIN)/python -m pytest -q -m slow  # whole grids, the defence evaluation, the zoo

bench: install
	$(BIN)/python benchmarks/run_all.py

lint: install
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) runs .pytest_cache
