# Every target creates .venv with the machine's python3 and installs the project when missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench lint docs notebooks urdf clean

CORE := CMakeLists.txt $(wildcard rss_pin/_core/*.cpp rss_pin/_core/*.hpp)

# the compiled core (rss_pin/_core) is built by the install: the system's C++ compiler is the one
# build requirement beyond PyPI (apt installs it where it is missing); the build tools come from PyPI
# and the build runs in this environment, so that a change to a C++ file rebuilds only what uses it
# (in build/, which the wheel test's build shares)
$(STAMP): pyproject.toml $(CORE)
	command -v c++ >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq g++ >/dev/null; }
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet 'scikit-build-core>=0.11' 'nanobind>=2.4' 'numpy>=2' 'cmake>=3.18' ninja
	$(BIN)/python -m pip install --quiet --no-build-isolation -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/rss-pin report --out report
	$(BIN)/rss-pin compare --out report/compare
	$(BIN)/rss-pin sweep examples/sweep_stability.yaml --out report/sweep/stability.parquet --figures report/sweep
	$(BIN)/rss-pin sweep examples/fidelity.yaml --out report/fidelity/fidelity.parquet --figures report/fidelity

# the tests that keep no real time in two processes (pytest-xdist, a test module to a process),
# then the ones that do (marked serial: lab runs, the emulated lab, the SpaceMouse, the run log's
# writer, the browser's), two at a time: a lab run keeps a third of a core busy and mostly waits
# on its clock, so two of them leave each other their deadlines (the browser's, which render in
# software, never beside each other); last those marked alone (a run pinned to a core, whose
# figures a neighbour's load moves), one by one; the exit code is a failure if any part failed
test: $(STAMP)
	$(BIN)/ruff check rss_pin solvers tests benchmarks docs
	$(MAKE) docs
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not serial" --durations=25; shared=$$?; \
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup -m "serial and not alone" --durations=25; paired=$$?; \
	$(BIN)/python -m pytest -q -m alone; alone=$$?; \
	exit $$(( shared || paired || alone ))

bench: $(STAMP)
	$(BIN)/python benchmarks/bench.py --json bench.json --readme README.md --details docs/benchmarks.md

# each notebook executed and saved with its outputs: the documentation renders them, and the tests
# hold them to what the notebooks print
notebooks: $(STAMP)
	$(BIN)/python docs/execute_notebooks.py

lint: $(STAMP)
	$(BIN)/ruff check rss_pin solvers tests benchmarks docs

# the documentation in docs/_build/html (Sphinx; every warning is an error). The figures page shows
# make demo's figures when report/ holds them: run make demo first for the full set.
docs: $(STAMP)
	$(BIN)/sphinx-build -E -W --keep-going -q -b html docs docs/_build/html

# regenerate the committed URDF from the xacro + YAML geometry
urdf: $(STAMP)
	$(BIN)/rss-pin urdf

clean:
	rm -rf $(VENV) report .pytest_cache docs/_build docs/_generated
