# legik_server: the real-time server's pieces (NatNet client and emulator, sources, pipeline,
# publishers, metrics); legikd is main.cpp on top. Boost.Beast is confined to http_session.cpp and
# ws_session.cpp (it is slow to compile).
file(GLOB legik_server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM legik_server_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(legik_server STATIC ${legik_server_sources})
add_library(legik::server ALIAS legik_server)
target_include_directories(legik_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_server PUBLIC legik::protocol legik::solver legik::config legik_version
                                          Boost::headers spdlog::spdlog fmt::fmt Threads::Threads
                                          nlohmann_json::nlohmann_json)
target_compile_definitions(legik_server PUBLIC BOOST_ASIO_NO_DEPRECATED)
target_compile_features(legik_server PUBLIC cxx_std_20)
legik_target(legik_server)

add_executable(legikd main.cpp)
target_link_libraries(legikd PRIVATE legik::server CLI11::CLI11)
legik_target(legikd)
