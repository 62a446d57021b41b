# pysph-edu: everything from a fresh Debian/Ubuntu machine with Python 3.11+.
#   make demo      the paper's cases with their figures and reference comparisons
#   make test      the regression tests at reduced sizes (5 min on two idle cores, the first
#                  build 1.5 min more); make test-full adds the fuzz, the fresh machine, every
#                  documented command, the notebooks and the checked build (6.5 min more)
#   make validate  the full-resolution validations, with the figures quoted in the issues
#                  (the drops at R/dx 20, 40, 80; the second code at H/40, H/80; the dam
#                  break's study at a/16 to a/128 and H/20 to H/80: two hours and more)
#   make front-study  the dam break's front at three resolutions, three dissipations (~30 min)
#   make bench     the speed benchmarks
#   make lab       the notebooks in JupyterLab
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

CHECKED ?= .venv-checked
# the tests run again against the checked build: tests/checked_tests.txt
UNIT_TESTS := $(shell cat tests/checked_tests.txt)

.PHONY: demo test test-full test-full-only test-checked validate front-study bench bench-peer setup lint lab clean

setup:
	@PYTHON=$(PYTHON) VENV=$(VENV) ./scripts/bootstrap.sh

demo: setup
	$(BIN)/pysph-edu demo --out $(OUT)/demo

# two processes (pytest-xdist), a line of progress at least every 45 s with the count done of
# the total (tests/conftest.py). `make test`: every regression check at a reduced size, without
# the tests marked `full`; `make test-full`: those too (the 200-variant fuzz, the fresh-machine
# set-up, every command README and --help give, the figure book, the notebooks), then the
# checked build. .ci/run runs make test, then make test-full's own part.
test: setup
	$(BIN)/python -P -m pytest -q -n 2 --durations=10 -m "not full" tests

test-full: test test-full-only

test-full-only: setup
	PYSPH_EDU_NOTEBOOKS=required $(BIN)/python -P -m pytest -q -n 2 --durations=10 -m full tests
	@$(MAKE) --no-print-directory test-checked

# The unit tests again against a build with -fcheck=all and floating-point traps
# (a separate environment, so that the optimised build stays as it is).
test-checked: setup
	@test -x $(CHECKED)/bin/python || $(PYTHON) -m venv $(CHECKED)
	@$(CHECKED)/bin/python -m pip install -q --disable-pip-version-check "meson-python>=0.15" \
		"meson>=1.1" ninja "numpy>=2" "matplotlib>=3.7" "pytest>=7" "hypothesis>=6"
	@echo "pysph-edu: building the checked extension (-fcheck=all -ffpe-trap=invalid,zero,overflow)"
	@PATH="$(abspath $(CHECKED))/bin:$$PATH" $(CHECKED)/bin/python -m pip install -q \
		--disable-pip-version-check --no-build-isolation \
		--config-settings=setup-args=-Dchecked=true --config-settings=build-dir=build/checked .
	@rm -rf build/checked-tests && mkdir -p build/checked-tests && cp -r tests build/checked-tests/
	cd build/checked-tests && ../../$(CHECKED)/bin/python -P -m pytest -q -p no:cacheprovider \
		$(addprefix tests/,$(UNIT_TESTS))

validate: setup
	@# every script of scripts/ that declares VALIDATIONS; a FAIL in any fails the target at the end
	$(BIN)/python scripts/validate.py --out $(OUT)

# not a check: how the dam break's front converges under three choices of dissipation
front-study: setup
	$(BIN)/python scripts/front_study.py --out $(OUT)/front_study

bench: setup
	$(BIN)/python benchmarks/bench_heat.py
	$(BIN)/python -m pip install -q --disable-pip-version-check scipy
	$(BIN)/python benchmarks/bench_heat_scipy.py
	$(BIN)/python benchmarks/bench_fluid.py
	$(BIN)/python benchmarks/bench_search.py --out $(OUT)/bench
	$(BIN)/python benchmarks/bench_memory.py

bench-peer: setup
	$(BIN)/python benchmarks/bench_peer.py --venv .venv-pysph --json $(OUT)/bench/peer.json
	$(BIN)/python benchmarks/bench_floor.py --peer-json $(OUT)/bench/peer.json
	$(BIN)/python -P -m pytest -q -s tests/cli/test_export_pysph.py

# the notebooks in JupyterLab (installed into the venv the first time)
lab: setup
	@test -x $(BIN)/jupyter-lab || $(BIN)/python -m pip install -q --disable-pip-version-check \
		jupytext "jupyterlab>=4"
	$(BIN)/jupyter lab notebooks/ $(if $(filter 0,$(shell id -u)),--allow-root)

lint: setup
	$(BIN)/python -m pip install -q ruff && $(BIN)/ruff check .

clean:
	rm -rf build $(OUT) $(VENV) $(CHECKED)
