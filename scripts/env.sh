# Environment of the project: source it (bash) after `make setup`.
#   . scripts/env.sh
# It puts the project venv first on PATH, points the ament and CMake search paths at the
# ROS 2 Jazzy wheels inside the venv, sources the colcon install tree when it exists, and
# keeps DDS discovery on this machine (loopback only).
_railtwin_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export RAILTWIN_ROOT="$_railtwin_root"
export VIRTUAL_ENV="$_railtwin_root/.venv"
case ":$PATH:" in *":$VIRTUAL_ENV/bin:"*) ;; *) export PATH="$VIRTUAL_ENV/bin:$PATH" ;; esac
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# One BLAS thread per process: the nodes run side by side on few cores, and the models are
# small matrices where threading only adds contention (measured: 3-7x slower with threads).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
if [ -f "$_railtwin_root/ros_ws/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables; allow that while sourcing them.
  case $- in *u*) _railtwin_u=1; set +u ;; *) _railtwin_u= ;; esac
  # shellcheck disable=SC1091
  . "$_railtwin_root/ros_ws/install/setup.bash"
  [ -n "$_railtwin_u" ] && set -u
  unset _railtwin_u
  # Fast DDS resource limits of the reliable KEEP_ALL streams (the file says why).
  _railtwin_dds="$_railtwin_root/ros_ws/install/railtwin_ros/share/railtwin_ros/config/fastdds_profiles.xml"
  if [ -f "$_railtwin_dds" ]; then
    export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_railtwin_dds}"
  fi
  unset _railtwin_dds
fi
unset _railtwin_root
