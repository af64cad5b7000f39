# faep::server — the faep/1 TCP server (Boost.Asio): framing, connections, the method table, the
# session threads, snapshots and recordings around faep::service (no faep::sim).
file(GLOB FAEP_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(faep_server ${FAEP_SERVER_SOURCES})
add_library(faep::server ALIAS faep_server)
target_include_directories(faep_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(faep_server PUBLIC cxx_std_17)
target_link_libraries(faep_server
  PUBLIC faep::proto faep::viewer
  PRIVATE faep::service
  PRIVATE Boost::boost Threads::Threads faep_warnings)
