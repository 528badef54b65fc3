# swarm_clf: the two set-up commands are `make demo` (the main job) and `make test`.
# Each creates or reuses the project venv (.venv, pinned wheels), builds the colcon
# workspace, then does its job. Nothing is reinstalled or rebuilt when nothing changed.
# With a sourced ROS 2 Jazzy (ROS_DISTRO=jazzy) no ros-jazzy-* wheel is installed: the
# venv sees the system's packages and only gets requirements-py.txt.

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
PYTHON ?= python3.11
VENV := .venv
STAMPS := .stamps
ENV := . tools/env.sh $(CURDIR)
SRC_FILES := $(shell find src -type f -not -path '*/__pycache__/*' -not -name '*.pyc')

# Main job options (make demo N=10 DURATION=60 STRATEGY=sa SEED=3 TRANSPORT=batched
# PLANT=robotarium_plant or PLANT=mujoco: any installed plant, by name or short name,
# entry points swarm_clf.plants;
# PROFILE=gritsbot: a robot profile of swarm_core.profiles)
N ?= 6
DURATION ?= 40.0
STRATEGY ?= clf_ca
SEED ?= 1
RUN ?= demo
TRANSPORT ?= per_robot
PLANT ?= simulator_node
PROFILE ?= table1
HOLD_DOMAIN := python -m swarm_ros.domains --if-unset --

.PHONY: all venv build demo table2 robotarium predictive sweep physics test clean distclean
all: build

ifeq ($(ROS_DISTRO),jazzy)
# The distro's rclpy is built for its system Python (3.12 on Ubuntu 24.04).
PYTHON := python3
$(STAMPS)/venv: requirements-py.txt
	mkdir -p $(STAMPS)
	$(PYTHON) -m venv --system-site-packages $(VENV)
	$(VENV)/bin/pip install -q -r requirements-py.txt
	touch $@
else
$(STAMPS)/venv: requirements.txt requirements-py.txt constraints.txt
	mkdir -p $(STAMPS)
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q -c constraints.txt -r requirements.txt -r requirements-py.txt
	touch $@
endif
venv: $(STAMPS)/venv

# Build with the venv (or the sourced distro) on the path, but not this workspace's
# install/: colcon records what was sourced at build time.
$(STAMPS)/build: $(STAMPS)/venv $(SRC_FILES)
	. tools/env.sh $(CURDIR) build; \
	  colcon build --symlink-install --event-handlers console_cohesion- summary+ --cmake-args -DBUILD_TESTING=OFF
	touch $@
build: $(STAMPS)/build

# The demo's four processes run on a ROS domain no other process uses (unless the caller
# set ROS_DOMAIN_ID), held for as long as the demo runs (swarm_ros.domains).
demo: $(STAMPS)/build
	$(ENV); $(HOLD_DOMAIN) python scripts/run_demo.py --num-robots $(N) --duration $(DURATION) \
	  --strategy $(STRATEGY) --seed $(SEED) --run-name $(RUN) --transport $(TRANSPORT) \
	  --plant $(PLANT) --profile $(PROFILE)

# The paper's Table 2 and Fig. 3-5: 2 x 100 runs of 40 s through the lockstep graph.
table2: $(STAMPS)/build
	$(ENV); python scripts/table2.py

# The paper's Robotarium experiment (Section 5.3, Fig. 6) on rps: 15 tests of 40 s through
# the graph with robotarium_plant, without and with rps's barrier certificate, and the
# Robotarium submission itself; results in docs/robotarium/.
robotarium: $(STAMPS)/build
	$(ENV); python scripts/robotarium.py

# Beyond the paper: clf_predictive beside clf_ca in the Table 2 set-up (N = 6, 12, 20, 100
# runs each, pure core), its variants and its cost -> docs/predictive/.
predictive: $(STAMPS)/build
	$(ENV); python scripts/predictive.py

# Beyond the paper: the default sweep of T, delay, loss and noise (about 10 minutes here,
# on a local Dask cluster of 2 workers; resumes if interrupted) -> docs/sweep/.
sweep: $(STAMPS)/build
	$(ENV); python scripts/sweep.py

# Beyond the paper (issue 21): the Table 2 set-up on the MuJoCo physics (clf_ca with the
# exact and the robust shield, and SA; N = 6, 20, 50; pose latency 0-2 periods, noise 0 and
# 2 mm), each cell beside the kinematic plant -> docs/physics/. Hours on 2 cores: it resumes
# from docs/physics/runs/ where it stopped; PHYSICS_ARGS=--report-only writes the report.
PHYSICS_ARGS ?=
physics: $(STAMPS)/build
	$(ENV); python scripts/physics.py $(PHYSICS_ARGS)

# Every package of src/ with a test folder (a new plant package too, without an edit
# here), core and glue first.
TEST_PACKAGES := src/swarm_core src/swarm_ros $(filter-out src/swarm_core src/swarm_ros,\
  $(patsubst %/test/,%,$(sort $(dir $(wildcard src/*/test/)))))

# Each package's tests run from the package folder (the ament linters check the current
# directory, as under `colcon test`), then the tests that span packages. pytest exits 5
# when it collects nothing, which fails the target.
# ROS_DOMAIN_ID: each pytest run holds a domain that no other process on the machine uses
# (swarm_ros.domains) for as long as it runs, unless the caller set ROS_DOMAIN_ID.
test: $(STAMPS)/build
	$(ENV); mypy --config-file mypy.ini
	$(ENV); for dir in $(TEST_PACKAGES); do \
	  (cd $$dir && $(HOLD_DOMAIN) python -m pytest -p no:cacheprovider -q --durations=15 test) || exit $$?; \
	done
	$(ENV); $(HOLD_DOMAIN) python -m pytest -p no:cacheprovider -q --durations=15 test

clean:
	rm -rf build install log $(STAMPS) .ros .pytest_cache
	find . -name __pycache__ -not -path './$(VENV)/*' -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
