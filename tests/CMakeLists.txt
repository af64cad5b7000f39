# One GoogleTest executable per unit-test file; integration tests alike.
# Test timeouts (s), times FAEP_TEST_TIMEOUT_SCALE (top-level CMakeLists.txt).
faep_test_timeout(FAEP_TIMEOUT_120 120)
faep_test_timeout(FAEP_TIMEOUT_300 300)
faep_test_timeout(FAEP_TIMEOUT_600 600)
faep_test_timeout(FAEP_TIMEOUT_900 900)
faep_test_timeout(FAEP_TIMEOUT_1800 1800)
file(GLOB FAEP_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
foreach(src ${FAEP_UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE faep::core faep::service faep::sim faep::proto faep::proto_report faep::server faep::viewer GTest::gtest_main GTest::gmock faep_warnings)
  target_include_directories(${name} SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE ${OCTOMAP_LIBRARIES})
  target_compile_definitions(${name} PRIVATE
    FAEP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    FAEP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${FAEP_TIMEOUT_900})
endforeach()

file(GLOB FAEP_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
foreach(src ${FAEP_INTEGRATION_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE faep::core faep::service faep::sim faep::proto faep::client GTest::gtest_main faep_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    FAEP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    FAEP_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  add_dependencies(${name} faep)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${FAEP_TIMEOUT_1800})
endforeach()

# Protocol: every PROTOCOL.md example and the committed recording validate against schemas/v1
# (python3-jsonschema of Debian, hence /usr/bin/python3).
set(FAEP_PYTHON /usr/bin/python3)
add_test(NAME protocol_examples_validate
  COMMAND ${FAEP_PYTHON} ${CMAKE_SOURCE_DIR}/proto-json/tools/validate_messages.py
          --protocol ${CMAKE_SOURCE_DIR}/proto-json/PROTOCOL.md)
add_test(NAME protocol_recording_validate
  COMMAND ${FAEP_PYTHON} ${CMAKE_SOURCE_DIR}/proto-json/tools/validate_messages.py
          --recording ${CMAKE_CURRENT_SOURCE_DIR}/data/recordings/maze_4s.ndjson)
# The page against itself and the server: every trajectory example from its control points, every
# error example from the request above it (a faep serve on loopback, stopped by the script).
add_test(NAME protocol_page_trajectories
  COMMAND ${FAEP_PYTHON} ${CMAKE_SOURCE_DIR}/proto-json/tools/check_page.py
          --trajectories ${CMAKE_SOURCE_DIR}/proto-json/PROTOCOL.md)
add_test(NAME protocol_page_errors
  COMMAND ${FAEP_PYTHON} ${CMAKE_SOURCE_DIR}/proto-json/tools/check_page.py
          --errors ${CMAKE_SOURCE_DIR}/proto-json/PROTOCOL.md ${CMAKE_BINARY_DIR}/bin/faep)
set_tests_properties(protocol_page_errors PROPERTIES TIMEOUT ${FAEP_TIMEOUT_120})
# The Python client's own tests (they start faep serve themselves; the README's example and
# examples/explore_maze.py each fly the maze to no_frontier).
add_test(NAME python_client_unittest
  COMMAND ${FAEP_PYTHON} -m unittest discover -s ${CMAKE_SOURCE_DIR}/clients/python/tests -v)
set_tests_properties(python_client_unittest PROPERTIES
  ENVIRONMENT "FAEP_BIN=${CMAKE_BINARY_DIR}/bin/faep;PYTHONPATH=${CMAKE_SOURCE_DIR}/clients/python"
  TIMEOUT ${FAEP_TIMEOUT_900})
# deploy/faep.service checked by systemd-analyze (verify and the hardening score); skipped when
# systemd-analyze is not installed.
add_test(NAME deploy_service_unit_check
  COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-service-unit ${CMAKE_BINARY_DIR}/bin/faep)
set_tests_properties(deploy_service_unit_check PROPERTIES SKIP_RETURN_CODE 77)
# deploy/k8s checked offline against the Kubernetes object schemas (npm kubernetes-models, installed
# by scripts/install-deps into tests/deploy/node_modules), and the checker's own mutation cases.
find_program(FAEP_NODE node)
if(FAEP_NODE)
  add_test(NAME k8s_manifests_check
    COMMAND ${FAEP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check-k8s-mutations.js
            ${CMAKE_SOURCE_DIR}/deploy/k8s ${CMAKE_BINARY_DIR}/bin/faep)
  set_tests_properties(k8s_manifests_check PROPERTIES TIMEOUT ${FAEP_TIMEOUT_300})
else()
  message(STATUS "node not found: k8s_manifests_check is not run (scripts/install-deps installs it)")
endif()
# The live viewer and the report page in a real browser (Debian's chromium, headless, driven over
# the DevTools protocol by tests/browser/cdp.py); skipped (77) only when chromium is not installed.
add_test(NAME browser_live_viewer
  COMMAND ${FAEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/live_viewer_test.py
          --faep ${CMAKE_BINARY_DIR}/bin/faep --artifacts ${CMAKE_BINARY_DIR}/browser-artifacts)
set_tests_properties(browser_live_viewer PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${FAEP_TIMEOUT_300} RUN_SERIAL TRUE)
add_test(NAME browser_report_page
  COMMAND ${FAEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/report_page_test.py
          --faep ${CMAKE_BINARY_DIR}/bin/faep --artifacts ${CMAKE_BINARY_DIR}/browser-artifacts)
set_tests_properties(browser_report_page PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${FAEP_TIMEOUT_600} RUN_SERIAL TRUE)
# faep serve --http: the session list and two viewer pages of a lockstep sim-vehicle session.
add_test(NAME browser_serve_http
  COMMAND ${FAEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/serve_http_test.py
          --faep ${CMAKE_BINARY_DIR}/bin/faep --artifacts ${CMAKE_BINARY_DIR}/browser-artifacts)
set_tests_properties(browser_serve_http PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${FAEP_TIMEOUT_600} RUN_SERIAL TRUE)
# The trajectory notification's `tour` (PROTOCOL.md), flown by faep sim-vehicle through faep serve --record.
add_test(NAME protocol_trajectory_tour
  COMMAND ${FAEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/trajectory_tour_test.py --faep ${CMAKE_BINARY_DIR}/bin/faep)
set_tests_properties(protocol_trajectory_tour PROPERTIES TIMEOUT ${FAEP_TIMEOUT_900})
# faep serve --http with a token: 401 for a missing or wrong one (plain HTTP, no browser).
add_test(NAME http_view_token
  COMMAND ${FAEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/http_token_test.py --faep ${CMAKE_BINARY_DIR}/bin/faep)
set_tests_properties(http_view_token PROPERTIES TIMEOUT ${FAEP_TIMEOUT_120})
