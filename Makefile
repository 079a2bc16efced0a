# The README's two commands are `make demo` and `make test`; both set up first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup demo test fuzz bench chromium docs clean

setup: $(STAMP)

# Re-install only when the dependency list changes; editable, so code edits need no re-install.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,dask]'
	touch $(STAMP)

demo: setup
	$(VENV)/bin/cable-sim life scenes/paper_robot.toml

test: setup
	$(PY) -m pytest -q

# The long property-based fuzz of bad inputs (tests/cli/test_fuzz.py): random seeds, 400
# examples per input kind (make test runs 30 fixed ones).
fuzz: setup
	HYPOTHESIS_PROFILE=fuzz $(PY) -m pytest -q tests/cli/test_fuzz.py

# Debian's Chromium for tests/viz/test_web_viewer.py (skipped without it); needs root,
# as in CI. Does nothing when Chromium is already installed.
chromium:
	@if [ -x /usr/bin/chromium ]; then \
		echo "chromium: /usr/bin/chromium is installed"; \
	else \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; \
	fi

# docs/scene_keys.md from the scene's section dataclasses (a test fails when it is stale).
docs: setup
	$(PY) -m cable_sim.scene.docs > docs/scene_keys.md

# Exudyn for benchmarks/bench_vs_exudyn.py, re-installed when the dependency list changes.
$(VENV)/.bench-installed: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]'
	touch $@

bench: setup $(VENV)/.bench-installed
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
