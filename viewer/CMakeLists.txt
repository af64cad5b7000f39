# faep::viewer — the live viewer: viewer model, per-session fan-out, HTTP + WebSocket server
# (Boost.Beast) and the page (web/*, embedded at build time by cmake/embed_files.cmake).
file(GLOB FAEP_VIEWER_WEB CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
string(REPLACE ";" "|" FAEP_VIEWER_WEB_ARG "${FAEP_VIEWER_WEB}")  # a ;-list would split the command
set(FAEP_VIEWER_ASSETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${FAEP_VIEWER_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${FAEP_VIEWER_ASSETS_CPP} "-DFILES=${FAEP_VIEWER_WEB_ARG}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${FAEP_VIEWER_WEB} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding viewer/web" VERBATIM)
file(GLOB FAEP_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(faep_viewer ${FAEP_VIEWER_SOURCES} ${FAEP_VIEWER_ASSETS_CPP})
add_library(faep::viewer ALIAS faep_viewer)
target_include_directories(faep_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(faep_viewer PUBLIC cxx_std_17)
target_link_libraries(faep_viewer
  PUBLIC faep::core nlohmann_json::nlohmann_json
  PRIVATE Boost::boost Threads::Threads faep_warnings)
