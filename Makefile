# Two commands: `make paper` (the main job) and `make test`. Each creates .venv if missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: paper test quick memory-check lint docs bench clean clean-cache

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,plot,io,docs,sweep]"
	$(BIN)/ancf warm-up
	touch $(STAMP)

paper: $(STAMP)
	$(BIN)/ancf paper --out results/paper

lint: $(STAMP)
	$(BIN)/ruff check src tests examples benchmarks
	$(BIN)/ruff format --check src tests examples benchmarks

# the documentation site (MkDocs, strict: a broken link or a missing docstring target fails) in build/site
docs: $(STAMP)
	$(BIN)/mkdocs build --strict --quiet

test: lint docs
	$(BIN)/python -m pytest -q

# the suite without the slow tests (long reference runs), for the edit-and-check loop
quick: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow and not memory"

# every solver once with Numba's bounds checks on: recompiles every kernel, so CI runs it once
memory-check: $(STAMP)
	$(BIN)/python -m pytest -q -m memory tests/test_memory_safety.py

# ancf against Exudyn on the stepped beam (benchmarks/README.md); Exudyn only for this target
bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	$(BIN)/python benchmarks/compare_exudyn.py

# Numba's cache does not see edits of a kernel that another file's kernel calls: after editing
# src/ancf/elements or assembly, run `make clean-cache`
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) results build
