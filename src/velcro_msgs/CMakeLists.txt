cmake_minimum_required(VERSION 3.22)
project(velcro_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

# ROS 2 from PyPI wheels: their exported targets name build-machine paths.
# A no-op on a regular ROS install (see the file for details).
include(cmake/fix_wheel_include_dirs.cmake)
velcro_fix_wheel_include_dirs()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PeelingEstimate.msg"
  "msg/ParticleCloud.msg"
  "msg/MotionPrimitive.msg"
  "msg/FilterStep.msg"
  "msg/StrapState.msg"
  "action/ExecutePrimitive.action"
  "action/PeelEpisode.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)

if(BUILD_TESTING)
  # Round trips over real DDS between two processes, and the Python linters.
  find_package(ament_cmake_pytest REQUIRED)
  foreach(_test interfaces_roundtrip episode_action flake8 pep257)
    ament_add_pytest_test(test_${_test} test/test_${_test}.py TIMEOUT 120)
  endforeach()
endif()
ament_package()
