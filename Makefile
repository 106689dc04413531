# forceguide: `make demo` runs the main job, `make test` runs every test. Each creates the
# Python environment it needs in .venv (packages from PyPI, versions pinned in pyproject.toml
# and below) and builds the C++ core with CMake.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
BUILD_DEPS := scikit-build-core==1.1.2 nanobind==3.1.0
CMAKE_GEN := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")

.PHONY: demo test test-cpp test-cpp-sanitize test-python bench install system-deps clean

# The main job: the thesis's obstacle course in closed-loop simulation, with shared control and
# without (the ablation), figures and an animation in runs/demo/.
demo: install
	$(VENV)/bin/forceguide sim corridor --layout 1 --seed 0 --out runs/demo/shared-control --video runs/demo/shared-control/corridor.gif
	$(VENV)/bin/forceguide sim corridor --layout 1 --seed 0 --no-shared-control --out runs/demo/no-shared-control

test: test-cpp test-cpp-sanitize test-python

bench: install
	$(VENV)/bin/forceguide bench --json

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q $(BUILD_DEPS)

# Always reinstalls: pip rebuilds the extension incrementally in build/ (scikit-build-core).
install: $(PY)
	$(PY) -m pip install -q --no-build-isolation ".[test,ros,ray]"

system-deps:
	@bash scripts/ensure-system-deps.sh

test-cpp: system-deps
	cmake -S core -B build/cpp-tests $(CMAKE_GEN) -DFORCEGUIDE_BUILD_TESTS=ON -DFORCEGUIDE_BUILD_BENCH=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build build/cpp-tests
	ctest --test-dir build/cpp-tests --output-on-failure

test-cpp-sanitize: system-deps
	cmake -S core -B build/cpp-asan $(CMAKE_GEN) -DFORCEGUIDE_BUILD_TESTS=ON -DFORCEGUIDE_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug
	cmake --build build/cpp-asan
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
		ctest --test-dir build/cpp-asan --output-on-failure

test-python: install
	$(PY) -m pytest -q tests

clean:
	rm -rf build $(VENV)
