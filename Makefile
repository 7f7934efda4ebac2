# mns_ros: set-up, main job and tests. Every target is idempotent and incremental: stamp
# files in .venv record what was built from which inputs, so a second run rebuilds nothing
# that is up to date.
#
#   make demo       set up .venv (if needed) and run the main job, `mns demo`
#   make test       set up .venv (if needed) and run the whole pytest suite (ruff included)
#   make test-unit  the unit tests alone (pytest -m "unit and not slow"), under a minute
#   make setup      set up only
#   make colcon-env .venv-colcon: the ROS wheels and pinned colcon, without this package
#                   (test/test_colcon_install.py builds the repository with it)

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
COLCON_VENV := .venv-colcon
BIN    := $(VENV)/bin
BUILD  := build/mns_msgs

MSG_SOURCES := $(wildcard msg_defs/msg/*.msg msg_defs/srv/*.srv) msg_defs/CMakeLists.txt msg_defs/package.xml

# Tests and demos stay on this host unless told otherwise (never multicast on the LAN).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup colcon-env demo test test-unit clean
.DEFAULT_GOAL := demo

setup: $(VENV)/.stamp-kernels

demo: setup
	$(BIN)/mns demo $(DEMO_ARGS)

test: setup colcon-env
	scripts/run-tests.sh $(TEST_ARGS)

test-unit: setup
	scripts/run-tests.sh -m "unit and not slow" $(TEST_ARGS)

$(VENV)/.stamp-python:
	scripts/install-system-deps.sh
	scripts/check-python.sh "$(PYTHON)"
	"$(PYTHON)" -m venv $(VENV)
	@touch $@

$(VENV)/.stamp-deps: $(VENV)/.stamp-python requirements.txt requirements-build.txt constraints.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check \
		-r requirements.txt -r requirements-build.txt -c constraints.txt
	@touch $@

# mns_msgs: the rosidl package in msg_defs/, built with cmake into the venv prefix.
$(VENV)/.stamp-msgs: $(VENV)/.stamp-deps $(MSG_SOURCES) scripts/build-msgs.sh
	scripts/build-msgs.sh $(VENV) $(BUILD)
	@touch $@

$(VENV)/.stamp-package: $(VENV)/.stamp-msgs setup.py setup.cfg package.xml mns_ros/graph.py
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $@

# The numba kernels, compiled once into their on-disk cache (not inside a test).
$(VENV)/.stamp-kernels: $(VENV)/.stamp-package $(wildcard mns_ros/models/*.py)
	$(BIN)/python -m mns_ros.models.warmup
	@touch $@

# A second venv, as a ROS machine would have it: ROS 2 and the third-party packages on the
# interpreter colcon runs on, but neither mns_ros nor mns_msgs (they come from the
# workspace's install space only).
colcon-env: $(COLCON_VENV)/.stamp

$(COLCON_VENV)/.stamp: $(VENV)/.stamp-python requirements.txt requirements-build.txt requirements-colcon.txt constraints.txt
	"$(PYTHON)" -m venv $(COLCON_VENV)
	$(COLCON_VENV)/bin/python -m pip install --quiet --disable-pip-version-check \
		-r requirements.txt -r requirements-build.txt -r requirements-colcon.txt -c constraints.txt
	@touch $@

clean:
	rm -rf $(VENV) $(COLCON_VENV) build *.egg-info
