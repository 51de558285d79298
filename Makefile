# The two set-up commands of the README:
#   make demo   runs the main job on embedded defaults (no hardware, no server)
#   make test   runs the whole test suite: linter (ruff, import-linter's layer
#               contracts), type checker, pytest
# Both create ./.venv on first use (it lives in the repo so that
# ../shared/tools/vcan-vm sees it).

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test lint typecheck pytest bench clean

$(STAMP): pyproject.toml setup.py onboard/durability/_fourpoint.c replay/loads/_halfcar.c \
		onboard/_records.c
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test,fleet,dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/motoprofile demo

test: $(STAMP) lint typecheck pytest

lint: $(STAMP)
	$(BIN)/ruff check onboard fleet replay motoprofile tests bench
	$(BIN)/lint-imports

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP)
	$(BIN)/pytest -n 2 tests

bench: $(STAMP)
	for f in bench/*.py; do $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info .mypy_cache .pytest_cache .ruff_cache .import_linter_cache .ci-out
