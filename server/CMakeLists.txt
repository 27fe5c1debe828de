# legik_server: the server's pieces (everything here but main.cpp), Boost.Asio headers.
# legikd: the real-time server. Boost.Asio/Beast stay in this folder's few translation units.
file(GLOB legik_server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM legik_server_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(legik_server STATIC ${legik_server_sources})
add_library(legik::server ALIAS legik_server)
target_include_directories(legik_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_server PUBLIC legik::protocol legik::solver legik::config
                                          Boost::headers Threads::Threads)
target_compile_features(legik_server PUBLIC cxx_std_20)
legik_target(legik_server)

add_executable(legikd main.cpp)
target_link_libraries(legikd PRIVATE legik::server legik_version spdlog::spdlog fmt::fmt)
legik_target(legikd)
