# faep::sim — scenes, ground truth, simulated depth camera and vehicle, the exploration runner.
file(GLOB_RECURSE FAEP_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(faep_sim ${FAEP_SIM_SOURCES})
add_library(faep::sim ALIAS faep_sim)
target_include_directories(faep_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(faep_sim SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_compile_features(faep_sim PUBLIC cxx_std_17)
target_link_libraries(faep_sim
  PUBLIC faep::core faep::service
  PRIVATE faep_warnings ${OCTOMAP_LIBRARIES} assimp::assimp)
