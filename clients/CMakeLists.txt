# Clients of the faep/1 protocol: the C++ client library (faep::client). The Python client lives in
# clients/python and is tested from tests/CMakeLists.txt.
add_library(faep_client cpp/src/client.cpp)
add_library(faep::client ALIAS faep_client)
target_include_directories(faep_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_compile_features(faep_client PUBLIC cxx_std_17)
target_link_libraries(faep_client
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE Boost::boost Threads::Threads faep_warnings)
# The ROS 1 bridge and simulator nodes (when ROS is installed; clients/ros/README.md).
add_subdirectory(ros)
