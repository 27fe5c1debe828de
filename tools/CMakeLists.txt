# legik: the CLI. One file per subcommand (cmd_*.cpp), registered in main.cpp. Everything but
# main.cpp goes into legik_tools, so tests can link the writers and parsers directly.
file(GLOB legik_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM legik_cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(legik_tools STATIC ${legik_cli_sources})
add_library(legik::tools ALIAS legik_tools)
target_include_directories(legik_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_tools PUBLIC legik::protocol legik::solver legik::config legik::server
                                         legik_version CLI11::CLI11 nlohmann_json::nlohmann_json
                                         fmt::fmt Threads::Threads)
# The bundled sample for `legik solve -t` (the legik_sample target in the top CMakeLists.txt).
target_compile_definitions(legik_tools PRIVATE LEGIK_SAMPLE_DIR="${CMAKE_BINARY_DIR}/sample")
legik_target(legik_tools)

add_executable(legik main.cpp)
target_link_libraries(legik PRIVATE legik::tools)
legik_target(legik)
