# faep::core — the algorithms. No sockets, no JSON.
file(GLOB_RECURSE FAEP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(faep_core ${FAEP_CORE_SOURCES})
add_library(faep::core ALIAS faep_core)
target_include_directories(faep_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(faep_core SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_compile_features(faep_core PUBLIC cxx_std_17)
target_link_libraries(faep_core
  PUBLIC Eigen3::Eigen
  PRIVATE faep_warnings ${OCTOMAP_LIBRARIES} NLopt::nlopt_cxx Threads::Threads)
