# faep::proto — JSON <-> core conversion (configuration, reports, protocol messages).
file(GLOB_RECURSE FAEP_PROTO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(faep_proto ${FAEP_PROTO_SOURCES})
add_library(faep::proto ALIAS faep_proto)
target_include_directories(faep_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(faep_proto PUBLIC cxx_std_17)
target_link_libraries(faep_proto
  PUBLIC faep::core faep::sim nlohmann_json::nlohmann_json
  PRIVATE faep_warnings)
