# libFuzzer targets (clang only; configure with -DFAEP_FUZZ=ON, see `make fuzz`). The framer and the
# protocol codec are compiled into the target itself so that libFuzzer's coverage sees them; the
# rest (core, sim) links as built (with the build's sanitizers).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FAEP_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
file(GLOB FAEP_FUZZ_PROTO_SOURCES ${CMAKE_SOURCE_DIR}/proto-json/src/*.cpp)
add_executable(fuzz_protocol fuzz_protocol.cpp ${CMAKE_SOURCE_DIR}/server/src/framer.cpp ${FAEP_FUZZ_PROTO_SOURCES})
target_include_directories(fuzz_protocol PRIVATE ${CMAKE_SOURCE_DIR}/server/include ${CMAKE_SOURCE_DIR}/proto-json/include)
# The codec's sources need libzstd (depth_codec.cpp); proto-json's imported target is not visible here.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
target_link_libraries(fuzz_protocol PRIVATE faep::core faep::service faep::sim nlohmann_json::nlohmann_json PkgConfig::ZSTD)
target_compile_options(fuzz_protocol PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
target_link_options(fuzz_protocol PRIVATE -fsanitize=fuzzer,address,undefined)

# Whole sessions through the real server (an in-process faep::server::Server on loopback): the server
# sources are compiled into the target for coverage; proto, sim and core link as built.
file(GLOB FAEP_FUZZ_SERVER_SOURCES ${CMAKE_SOURCE_DIR}/server/src/*.cpp)
# The viewer of `faep serve --http` (faep::viewer, Beast) is not on the fuzzed path: left out.
list(FILTER FAEP_FUZZ_SERVER_SOURCES EXCLUDE REGEX "http_view\\.cpp$")
add_executable(fuzz_session fuzz_session.cpp ${FAEP_FUZZ_SERVER_SOURCES})
target_include_directories(fuzz_session PRIVATE ${CMAKE_SOURCE_DIR}/server/include)
target_link_libraries(fuzz_session PRIVATE faep::proto faep::service faep::core faep::sim Boost::boost Threads::Threads)
target_compile_options(fuzz_session PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
target_link_options(fuzz_session PRIVATE -fsanitize=fuzzer,address,undefined)
