# faep::proto — JSON <-> core conversion (configuration, reports, protocol messages).
# libzstd (Debian libzstd-dev): lossless compressed depth frames (depth_codec.h).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
file(GLOB_RECURSE FAEP_PROTO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER FAEP_PROTO_SOURCES EXCLUDE REGEX "/report_json\\.cpp$")
add_library(faep_proto ${FAEP_PROTO_SOURCES})
add_library(faep::proto ALIAS faep_proto)
target_include_directories(faep_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(faep_proto PUBLIC cxx_std_17)
target_link_libraries(faep_proto
  PUBLIC faep::core faep::service nlohmann_json::nlohmann_json
  PRIVATE faep_warnings PkgConfig::ZSTD)

# Run reports as JSON need the simulator's RunReport: a target of their own, so faep::proto (and
# the server) do not depend on faep::sim.
add_library(faep_proto_report ${CMAKE_CURRENT_SOURCE_DIR}/src/report_json.cpp)
add_library(faep::proto_report ALIAS faep_proto_report)
target_link_libraries(faep_proto_report
  PUBLIC faep::proto faep::sim
  PRIVATE faep_warnings)
