# legik_config: the JSON configuration schema shared by `legik solve --config` and legikd.
file(GLOB legik_config_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(legik_config STATIC ${legik_config_sources})
add_library(legik::config ALIAS legik_config)
target_include_directories(legik_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_config PUBLIC legik::solver nlohmann_json::nlohmann_json)
target_compile_features(legik_config PUBLIC cxx_std_20)
legik_target(legik_config)
