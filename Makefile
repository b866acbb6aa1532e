# diff_drive_tracking: set-up, main job and tests in a local virtual environment.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export ROS_LOG_DIR ?= $(CURDIR)/build/ros_log

.PHONY: demo test fuzz compat mutants venv clean

venv: $(STAMP)

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ddt experiment

# Every test, on TEST_JOBS processes side by side (pytest-xdist; each its own ROS domains).
# The fuzz tests run a fifth of their examples here; make fuzz runs all 10 000.
TEST_JOBS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -n $(TEST_JOBS)

fuzz: $(STAMP)
	DDT_FUZZ=full $(BIN)/python -m pytest -q test/test_fuzz.py

# The pure core on the other supported stack: Python 3.12 with numpy 1.26 (Ubuntu 24.04's).
# No ROS there: the tests marked ros are deselected, and the modules marked ros as a whole
# (they import the ROS stack) are not collected (test/conftest.py).
COMPAT_PYTHON ?= python3.12
COMPAT_VENV := .venv-compat
compat:
	@$(COMPAT_PYTHON) -c 'import sys' 2>/dev/null || \
	    { echo "compat: no working $(COMPAT_PYTHON); set COMPAT_PYTHON=/path/to/python3.12"; exit 1; }
	test -x $(COMPAT_VENV)/bin/python || $(COMPAT_PYTHON) -m venv $(COMPAT_VENV)
	$(COMPAT_VENV)/bin/pip install --quiet --disable-pip-version-check \
	    numpy==1.26.4 scipy==1.17.1 PyYAML==6.0.4 pytest==9.2.0 pytest-timeout==2.4.0 \
	    hypothesis==6.170.15 sortedcontainers==2.4.0 osqp==1.1.3 joblib==1.6.0 \
	    Jinja2==3.1.6 MarkupSafe==3.0.4 mujoco==3.17.0 absl-py==2.5.1 etils==1.15.0 \
	    glfw==2.11.1 PyOpenGL==4.0.0 websockets==17.4
	$(COMPAT_VENV)/bin/python -m pytest -q -p no:cacheprovider -m "not ros"

# Mutation testing of the core's control modules (setup.cfg [mutmut]; not part of make test):
# every mutant of the laws, the tracker, the estimator, the plan follower, the time law and
# supervision against their unit tests, then the score per module (docs/mutation.md).
# No ROS domain probe: the mutants run in forked processes, which must not inherit DDS.
mutants: $(STAMP)
	rm -rf mutants
	DDT_TEST_DOMAIN_ID=0 $(BIN)/mutmut run --max-children $(or $(JOBS),2)
	$(BIN)/python test/mutation_scores.py

clean:
	rm -rf $(VENV) $(COMPAT_VENV) build install log *.egg-info mutants
