# One entry point for people and CI.  `make run` and `make test` set everything up on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PACKAGES := $(wildcard src/ship_*)
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: venv run test lint format bench colcon clean

venv: $(STAMP)

$(STAMP): requirements.txt $(wildcard src/*/setup.py)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps $(addprefix -e ,$(PACKAGES))
	@# editable installs get no bytecode from pip, and where PYTHONDONTWRITEBYTECODE is set (this
	@# machine, many CI images) every process compiled the packages again: 0.1-0.2 s of each start
	$(PY) -m compileall -q -j 0 $(PACKAGES) >/dev/null
	$(PY) scripts/compile_kernels.py
	touch $@

# The main job: the uncertain ship sailing the parabola through the paper's river, Q^u on,
# end to end (bag, figures, summary) in runs/; then where the paper's exact runs are.
run: $(STAMP)
	$(VENV)/bin/ship-sim run paper_path_sailing_compensated
	@echo "make run: the paper's own runs: $(VENV)/bin/ship-sim run paper_uncertain_compensated" \
	  "(Figs. 10-14; paper_nominal: Figs. 5-8; paper_uncertain_uncompensated: Fig. 9); ship-sim list shows every scenario"

# Every test.  pytest's exit code 5 means no test was collected: that is a failure here.
# DDS tests run in parallel (pytest-xdist): each test takes its own ROS_DOMAIN_ID
# (tests/conftest.py); --dist loadfile keeps a file's module fixtures in one worker.
TEST_WORKERS ?= 3
# A DDS test that fails is run again (pytest-rerunfailures; -rR names every rerun in the summary):
# in two clean-clone runs of the 658 tests on a loaded 2-core machine, three failed once
# each (one since fixed, one reworded, one not understood: see the README).
# --durations=20: the slowest tests in every log, to keep CI within its 25 minutes.
TEST_RERUNS ?= 2
test: $(STAMP)
	@$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile --reruns $(TEST_RERUNS) -rR --durations=20; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; fi; exit $$rc

# ruff, then the packages' layers (import-linter's contracts in pyproject.toml: docs/architecture.md).
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/lint-imports

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

# The graph's speed as a user measures it (ship-sim run from a shell, /clock counted outside,
# the ping-pong in the same run, a py-spy profile per process); the performance report (one
# table, every row measured in one run); the switching study; the sweep engine; the
# allocation solvers side by side; the baseline laws in the engine (docs/benchmark.md).
bench: $(STAMP)
	$(PY) bench/graph_as_user.py --profile
	$(PY) bench/report.py
	$(PY) bench/switching_forms.py
	$(PY) bench/bench_sweep.py
	$(PY) bench/bench_allocation.py
	$(PY) bench/bench_baselines.py

# The ROS way: build the packages with colcon and run their tests with colcon test, inside
# the venv so it finds rclpy (docker/Dockerfile runs the same scripts on ros:jazzy).
colcon: $(STAMP)
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH scripts/build_workspace.sh
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH scripts/test_workspace.sh

clean:
	rm -rf $(VENV) ros2_ws/build ros2_ws/install ros2_ws/log
