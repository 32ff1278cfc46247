cmake_minimum_required(VERSION 3.16)
project(railtwin_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/AccelBlock.msg"
  "msg/Spectrum.msg"
  "msg/Detection.msg"
  "msg/Impulse.msg"
  "msg/ComparisonRow.msg"
  "msg/Comparison.msg"
  "srv/SetRate.srv"
  DEPENDENCIES std_msgs
)

# The ROS 2 Jazzy PyPI wheels ship CMake export files whose imported targets list
# include directories of the container the wheels were built in. Those folders do
# not exist on a user's machine and CMake's generate step refuses them. Drop every
# non-existent, literal include directory of the imported targets seen here; keep
# generator expressions untouched. On an apt-installed Jazzy every folder exists,
# so this loop changes nothing there.
get_directory_property(_railtwin_imported IMPORTED_TARGETS)
foreach(_target IN LISTS _railtwin_imported)
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    continue()
  endif()
  set(_kept "")
  foreach(_dir IN LISTS _dirs)
    if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
      list(APPEND _kept "${_dir}")
    endif()
  endforeach()
  set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
