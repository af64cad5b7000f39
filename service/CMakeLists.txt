# faep::service — one vehicle's planning service: the planning session, live ingestion, the run
# configuration, session snapshots and the recording file. No sockets; JSON only inside snapshot.cpp.
file(GLOB FAEP_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(faep_service ${FAEP_SERVICE_SOURCES})
add_library(faep::service ALIAS faep_service)
target_include_directories(faep_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(faep_service PUBLIC cxx_std_17)
target_link_libraries(faep_service
  PUBLIC faep::core
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads faep_warnings)
