# legik_protocol: file formats and wire formats. Depends on nothing but the standard library.
file(GLOB legik_protocol_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(legik_protocol STATIC ${legik_protocol_sources})
add_library(legik::protocol ALIAS legik_protocol)
target_include_directories(legik_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_features(legik_protocol PUBLIC cxx_std_20)
legik_target(legik_protocol)
