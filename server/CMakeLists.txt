# legikd: the real-time server. Boost.Asio/Beast stay in this folder's few translation units.
add_executable(legikd main.cpp)
target_link_libraries(legikd PRIVATE legik::protocol legik::solver legik::config legik_version
                                     spdlog::spdlog fmt::fmt Threads::Threads)
legik_target(legikd)
