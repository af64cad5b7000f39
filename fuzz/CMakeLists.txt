# libFuzzer targets (clang only; configure with -DFAEP_FUZZ=ON, see `make fuzz`). The framer and the
# protocol codec are compiled into the target itself so that libFuzzer's coverage sees them; the
# rest (core, sim) links as built (with the build's sanitizers).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FAEP_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
file(GLOB FAEP_FUZZ_PROTO_SOURCES ${CMAKE_SOURCE_DIR}/proto-json/src/*.cpp)
add_executable(fuzz_protocol fuzz_protocol.cpp ${CMAKE_SOURCE_DIR}/server/src/framer.cpp ${FAEP_FUZZ_PROTO_SOURCES})
target_include_directories(fuzz_protocol PRIVATE ${CMAKE_SOURCE_DIR}/server/include ${CMAKE_SOURCE_DIR}/proto-json/include)
target_link_libraries(fuzz_protocol PRIVATE faep::core faep::service faep::sim nlohmann_json::nlohmann_json)
target_compile_options(fuzz_protocol PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
target_link_options(fuzz_protocol PRIVATE -fsanitize=fuzzer,address,undefined)
