# Two commands on a fresh Debian 12 machine with Python 3.11:  make demo   and   make test.
# Each sets up what it needs (a venv with pinned ROS 2 Jazzy wheels, a colcon build) and is a
# fast no-op when that is already done.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.lvs-installed
BUILD_STAMP := install/.lvs-built
SOURCES := $(shell find lvs_ros lvs_interfaces config urdf launch resource -type f \
             -not -name '*.pyc' -not -path '*/__pycache__/*' 2>/dev/null) setup.py setup.cfg package.xml

export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: all venv build lint test demo figures clean
all: build

venv: $(VENV_STAMP)
$(VENV_STAMP): requirements.txt scripts/fix_wheel_cmake_paths.py
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11) and "Python 3.11 is required (the pinned ROS 2 wheels are cp311)")'
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(VPY) scripts/fix_wheel_cmake_paths.py $(VENV)
	touch $@

build: $(BUILD_STAMP)
$(BUILD_STAMP): $(VENV_STAMP) $(SOURCES)
	source scripts/ros_env.sh && colcon --log-base log build --base-paths . lvs_interfaces \
	  --build-base build --install-base install \
	  --event-handlers console_cohesion- status- summary+ \
	  --cmake-args -DPython3_EXECUTABLE=$$(which python) -DBUILD_TESTING=OFF
	scripts/install_lvs_wrapper.sh
	touch $@

# ruff (pinned in requirements.txt, rules in ruff.toml) over the sources and the tests.
RUFF ?= $(VENV)/bin/ruff
lint:
	$(RUFF) check lvs_ros test

test: $(BUILD_STAMP)
	$(MAKE) --no-print-directory lint
	scripts/run_tests.sh

# The main job, its outputs under out/demo/ (the tracked tree stays as it is): the offline fits
# of both presets (paper: the 3-DOF fit beside eq. 4-5 and its R(j3) table; hoap1: the R(j3)
# table and its plots; the tables are the ones config/ ships, written again identically), a
# rebuild so that the graph uses the tables just written, then the servo runs. A second
# `make demo` with nothing changed is a no-op; `make -B demo` runs it again.
# docs/figures/ is made by `make figures` and committed with the numbers it shows.
DEMO_OUT := out/demo
demo: $(DEMO_OUT)/summary.json
$(DEMO_OUT)/summary.json: $(BUILD_STAMP)
	mkdir -p $(DEMO_OUT)
	source scripts/ros_env.sh && lvs fit --robot paper --plots $(DEMO_OUT) --json $(DEMO_OUT)/paper_fit_3dof.json \
	  && lvs fit --robot hoap1 --no-3dof --plots $(DEMO_OUT)
	$(MAKE) --no-print-directory build
	source scripts/ros_env.sh && lvs demo --summary $@.tmp --plot $(DEMO_OUT)/demo_trajectories.png
	mv $@.tmp $@

# The committed figures of docs/ (the fits and the demo's trajectories), made from the current code.
figures: $(BUILD_STAMP)
	source scripts/ros_env.sh && lvs fit --robot paper --plots docs/figures --json docs/figures/paper_fit_3dof.json \
	  && lvs fit --robot hoap1 --no-3dof --plots docs/figures
	$(MAKE) --no-print-directory build
	source scripts/ros_env.sh && lvs demo --summary out/figures/summary.json --plot docs/figures/demo_trajectories.png

clean:
	rm -rf build install log
