# diff_drive_tracking: set-up, main job and tests in a local virtual environment.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export ROS_LOG_DIR ?= $(CURDIR)/build/ros_log

.PHONY: demo test compat venv clean

venv: $(STAMP)

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ddt experiment

test: $(STAMP)
	$(BIN)/python -m pytest

# The pure core on the other supported stack: Python 3.12 with numpy 1.26 (Ubuntu 24.04's).
# No ROS there: the modules that import ROS or the bag libraries are left out by name, and
# the ROS tests of the remaining modules are deselected by their marker.
COMPAT_PYTHON ?= python3.12
COMPAT_VENV := .venv-compat
ROS_TEST_MODULES := test_flake8 test_pep257 test_conversions test_nodes test_parameter_files \
                    test_processes test_bag_file test_recorder test_experiment test_follow_path \
                    test_faults test_ecosystem test_fleet test_tune test_benchmark \
                    test_runtime_parameters
compat:
	@$(COMPAT_PYTHON) -c 'import sys' 2>/dev/null || \
	    { echo "compat: no working $(COMPAT_PYTHON); set COMPAT_PYTHON=/path/to/python3.12"; exit 1; }
	test -x $(COMPAT_VENV)/bin/python || $(COMPAT_PYTHON) -m venv $(COMPAT_VENV)
	$(COMPAT_VENV)/bin/pip install --quiet --disable-pip-version-check \
	    numpy==1.26.4 scipy==1.17.1 PyYAML==6.0.4 pytest==9.2.0 pytest-timeout==2.4.0 \
	    hypothesis==6.170.15 sortedcontainers==2.4.0
	$(COMPAT_VENV)/bin/python -m pytest -q -p no:cacheprovider -m "not ros" \
	    $(foreach m,$(ROS_TEST_MODULES),--ignore=test/$(m).py)

clean:
	rm -rf $(VENV) $(COMPAT_VENV) build install log *.egg-info
