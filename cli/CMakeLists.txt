# The `faep` command-line tool: one executable, one subcommand per file.
file(GLOB FAEP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(faep ${FAEP_CLI_SOURCES})
target_compile_definitions(faep PRIVATE FAEP_VERSION="${PROJECT_VERSION}")
target_link_libraries(faep PRIVATE faep::core faep::service faep::sim faep::proto faep::proto_report faep::server faep::client CLI11::CLI11 faep_warnings Threads::Threads)
