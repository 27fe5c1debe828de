# legik_server: the real-time server's pieces (NatNet client and emulator, sources, pipeline,
# publishers, metrics); legikd is main.cpp on top. Boost.Beast is confined to http_session.cpp and
# ws_session.cpp (it is slow to compile).
file(GLOB legik_server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM legik_server_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
# The dashboard (server/web/) is compiled in as byte arrays: legikd serves it from memory.
file(GLOB legik_web_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
set(legik_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_files.cpp)
add_custom_command(OUTPUT ${legik_web_cpp}
                   COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/web
                           -DOUTPUT=${legik_web_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
                   DEPENDS ${legik_web_files} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
                           ${PROJECT_SOURCE_DIR}/cmake/embed_common.cmake
                   COMMENT "Embedding the dashboard (server/web)" VERBATIM)
add_library(legik_server STATIC ${legik_server_sources} ${legik_web_cpp})
add_library(legik::server ALIAS legik_server)
target_include_directories(legik_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_server PUBLIC legik::protocol legik::solver legik::config legik_version
                                          Boost::headers spdlog::spdlog fmt::fmt Threads::Threads
                                          nlohmann_json::nlohmann_json)
target_compile_definitions(legik_server PUBLIC BOOST_ASIO_NO_DEPRECATED)
target_compile_features(legik_server PUBLIC cxx_std_20)
legik_target(legik_server)
# The NATS output (server/nats_publisher.cpp) needs the official C client, Debian's libnats-dev.
# Its CMake config (cnats-config.cmake) names a static library Debian does not ship, so the
# library is found directly.
find_path(LEGIK_NATS_INCLUDE_DIR nats/nats.h)
find_library(LEGIK_NATS_LIBRARY nats)
if(LEGIK_NATS_INCLUDE_DIR AND LEGIK_NATS_LIBRARY)
  target_include_directories(legik_server SYSTEM PUBLIC ${LEGIK_NATS_INCLUDE_DIR})
  target_link_libraries(legik_server PUBLIC ${LEGIK_NATS_LIBRARY})
  target_compile_definitions(legik_server PUBLIC LEGIK_HAVE_NATS=1)
  set(LEGIK_HAVE_NATS ON PARENT_SCOPE)
else()
  target_compile_definitions(legik_server PUBLIC LEGIK_HAVE_NATS=0)
  set(LEGIK_HAVE_NATS OFF PARENT_SCOPE)
  message(WARNING "libnats-dev not found: legikd is built without the NATS output (outputs.nats, --nats) and "
                  "its tests are skipped; tools/setup.sh installs it")
endif()

add_executable(legikd main.cpp)
target_link_libraries(legikd PRIVATE legik::server CLI11::CLI11)
legik_target(legikd)
