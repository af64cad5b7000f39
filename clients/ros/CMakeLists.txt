# The ROS 1 bridge (issue #21), plain CMake on Debian's ROS packages (pkg-config; no catkin). Built
# when roscpp is installed (scripts/install-deps --ros) and FAEP_ROS is on; else its tests skip.
# The ROS tests (clients/ros/tests) are always registered; without the ROS build they exit 77
# (skipped) saying what to install. They start roscore and servers on loopback only.
if(BUILD_TESTING)
  faep_test_timeout(FAEP_TIMEOUT_1800 1800)
  foreach(t ros_loop ros_bag ros_topics ros_bad_input ros_markers ros_setpoints)
    add_test(NAME ${t} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${t}.py)
    set_tests_properties(${t} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${FAEP_TIMEOUT_1800}
      ENVIRONMENT "FAEP_BIN_DIR=${CMAKE_BINARY_DIR}/bin;PYTHONUNBUFFERED=1")
  endforeach()
  # ros_bag runs alone: rosbag record and play beside the city scene tests starve on 2 cores.
  set_tests_properties(ros_bag PROPERTIES RUN_SERIAL TRUE)
endif()
if(NOT FAEP_ROS)
  message(STATUS "faep ROS bridge: off (-DFAEP_ROS=OFF)")
  return()
endif()
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(FAEP_ROSCPP QUIET IMPORTED_TARGET roscpp tf2_ros)
endif()
find_library(FAEP_ROSBAG_STORAGE_LIB rosbag_storage)
find_library(FAEP_CONSOLE_BRIDGE_LIB console_bridge)
find_library(FAEP_ROSLZ4_LIB roslz4)
find_path(FAEP_SENSOR_MSGS_DIR sensor_msgs/Image.h)
# rosbag/bag.h includes pluginlib, class_loader and their rcpputils / rcutils, which Debian
# installs one folder deeper (/usr/include/<name>/<name>/).
set(FAEP_ROSBAG_EXTRA_INCLUDES)
foreach(dep pluginlib class_loader rcpputils rcutils ament_index_cpp)
  if(EXISTS /usr/include/${dep}/${dep})
    list(APPEND FAEP_ROSBAG_EXTRA_INCLUDES /usr/include/${dep})
  endif()
endforeach()
find_path(FAEP_PLUGINLIB_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
if(NOT FAEP_ROSCPP_FOUND OR NOT FAEP_ROSBAG_STORAGE_LIB OR NOT FAEP_SENSOR_MSGS_DIR OR NOT FAEP_PLUGINLIB_DIR)
  message(STATUS "faep ROS bridge: not built (roscpp, tf2_ros, rosbag_storage or sensor_msgs missing: scripts/install-deps --ros)")
  return()
endif()
message(STATUS "faep ROS bridge: built (roscpp ${FAEP_ROSCPP_roscpp_VERSION})")

# ROS input checks, stamp sync and bag reading: shared by the bridge and `faep replay --bag`; the
# bridge's trajectory queue (here so that its unit test needs no ROS node).
add_library(faep_ros_io src/frame_assembler.cpp src/bag_reader.cpp src/trajectory_queue.cpp)
add_library(faep::ros_io ALIAS faep_ros_io)
target_include_directories(faep_ros_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(faep_ros_io SYSTEM PRIVATE ${FAEP_ROSBAG_EXTRA_INCLUDES})
target_link_libraries(faep_ros_io
  PUBLIC PkgConfig::FAEP_ROSCPP Eigen3::Eigen nlohmann_json::nlohmann_json
         ${FAEP_ROSBAG_STORAGE_LIB} ${FAEP_CONSOLE_BRIDGE_LIB} ${FAEP_ROSLZ4_LIB}
  PRIVATE faep_warnings)
target_compile_features(faep_ros_io PUBLIC cxx_std_17)

# The bridge: faep::client only (the planner is never linked in); octomap reads map.get's tree.
add_executable(faep_ros_bridge src/bridge.cpp src/bridge_outputs.cpp src/ros_output.cpp)
target_include_directories(faep_ros_bridge PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(faep_ros_bridge PRIVATE faep::ros_io faep::client ${OCTOMAP_LIBRARIES} faep_warnings)

# The simulator node: faep's scenes, renderer and vehicle.
add_executable(faep_ros_sim src/sim_node.cpp)
target_link_libraries(faep_ros_sim PRIVATE faep::sim faep::proto PkgConfig::FAEP_ROSCPP faep_warnings)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(frame_assembler_test tests/frame_assembler_test.cpp)
  target_link_libraries(frame_assembler_test PRIVATE faep::ros_io GTest::gtest_main faep_warnings)
  gtest_discover_tests(frame_assembler_test DISCOVERY_TIMEOUT 60)
  # Prefixed ros_ so that `ctest -R ros_` runs it with the other ROS tests.
  add_executable(trajectory_queue_test tests/trajectory_queue_test.cpp)
  target_link_libraries(trajectory_queue_test PRIVATE faep::ros_io GTest::gtest_main faep_warnings)
  gtest_discover_tests(trajectory_queue_test TEST_PREFIX ros_ DISCOVERY_TIMEOUT 60)
endif()
