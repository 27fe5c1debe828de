# legik: the CLI. One file per subcommand (cmd_*.cpp), registered in main.cpp.
file(GLOB legik_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(legik ${legik_cli_sources})
target_include_directories(legik PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(legik PRIVATE legik::protocol legik::solver legik::config legik::server legik_version
                                    CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
legik_target(legik)
