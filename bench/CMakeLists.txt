# Micro-benchmarks (Google Benchmark), one executable.
file(GLOB FAEP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(FAEP_BENCH_SOURCES)
  add_executable(faep_bench ${FAEP_BENCH_SOURCES})
  target_include_directories(faep_bench SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(faep_bench PRIVATE faep::core faep::sim benchmark::benchmark_main ${OCTOMAP_LIBRARIES} faep_warnings)
endif()

# The faep/1 server: ingest throughput, request latency, in-process comparison.
add_executable(faep_server_bench ${CMAKE_CURRENT_SOURCE_DIR}/server_throughput.cpp)
target_link_libraries(faep_server_bench PRIVATE faep::server faep::client faep::service faep::sim faep::proto benchmark::benchmark faep_warnings)

# Depth streams (raw, zstd, decimated): encode and decode + integrate per frame, interleaved
# (scripts/bench-bandwidth).
add_executable(faep_bandwidth_bench ${CMAKE_CURRENT_SOURCE_DIR}/bandwidth_frames.cpp)
target_link_libraries(faep_bandwidth_bench PRIVATE faep::core faep::service faep::sim faep::proto faep_warnings)
