# Copyright 2026 swarm_clf developers
# SPDX-License-Identifier: Apache-2.0
#
# Sourced by the Makefile (bash): puts ROS 2 Jazzy, the Python dependencies and, once
# built, this workspace's install/ on the environment. Two cases:
#   - a sourced ROS 2 Jazzy (ROS_DISTRO=jazzy, e.g. /opt/ros/jazzy): use it as it is; the
#     venv only adds the pure-Python libraries of requirements-py.txt;
#   - otherwise: the venv holds the ros-jazzy-* wheels and is itself an ament prefix.
# Usage: . tools/env.sh <workspace root> [build]
#   build: leave this workspace's install/ off (colcon records what was sourced).
_ws="$1"
_for_build="${2:-}"
_venv="$_ws/.venv"
if [ -f "$_venv/bin/activate" ]; then
  # shellcheck disable=SC1091
  . "$_venv/bin/activate"
fi
if [ "${ROS_DISTRO:-}" != "jazzy" ]; then
  # The wheels' venv is an ament prefix: colcon and ament_index need it on the path.
  export AMENT_PREFIX_PATH="$_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
# Logs and other ROS state stay inside the workspace, discovery stays on this machine
# unless the caller chose otherwise.
export ROS_HOME="${ROS_HOME:-$_ws/.ros}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# More initial participant announcements: cross-process discovery under 0.5 s.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_ws/tools/fastdds_profile.xml}"
if [ -z "$_for_build" ] && [ -f "$_ws/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  . "$_ws/install/setup.bash"
fi
unset _ws _venv _for_build
