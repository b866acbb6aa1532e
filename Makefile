# diff_drive_tracking: set-up, main job and tests in a local virtual environment.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export ROS_LOG_DIR ?= $(CURDIR)/build/ros_log

.PHONY: demo test lint venv clean

venv: $(STAMP)

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ddt table

test: $(STAMP)
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) build install log *.egg-info
