# libFuzzer targets (clang only): cmake -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ -DLEGIK_BUILD_FUZZERS=ON
# Each target compiles the parser it drives with coverage instrumentation, ASan and UBSan.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LEGIK_BUILD_FUZZERS needs clang (libFuzzer)")
endif()

# legik_add_fuzzer(name SOURCES a.cpp ...): one libFuzzer executable.
function(legik_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  legik_set_warnings(${name})
endfunction()

legik_add_fuzzer(fuzz_trc_reader SOURCES fuzz_trc_reader.cpp ${PROJECT_SOURCE_DIR}/protocol/trc_reader.cpp
                 ${PROJECT_SOURCE_DIR}/protocol/trial.cpp)
legik_add_fuzzer(fuzz_natnet_parser SOURCES fuzz_natnet_parser.cpp
                 ${PROJECT_SOURCE_DIR}/protocol/natnet_parser.cpp
                 ${PROJECT_SOURCE_DIR}/protocol/natnet_encoder.cpp
                 ${PROJECT_SOURCE_DIR}/protocol/natnet_types.cpp
                 ${PROJECT_SOURCE_DIR}/protocol/natnet_error.cpp)
file(GLOB legik_fuzz_c3d_sources ${PROJECT_SOURCE_DIR}/protocol/c3d_*.cpp)
legik_add_fuzzer(fuzz_c3d_reader SOURCES fuzz_c3d_reader.cpp ${legik_fuzz_c3d_sources}
                 ${PROJECT_SOURCE_DIR}/protocol/trial.cpp)

# The config loaders: legik solve's chain config and legikd's server config.
# The chain schema names the marker protocols (solver/marker_sets, its embedded files): the
# config sources are compiled (instrumented) here, the solver library is linked as it is.
set(legik_fuzz_config_sources ${PROJECT_SOURCE_DIR}/config/chain_config.cpp
    ${PROJECT_SOURCE_DIR}/config/config_error.cpp ${PROJECT_SOURCE_DIR}/config/load_config.cpp
    ${PROJECT_SOURCE_DIR}/config/leg_setup.cpp ${PROJECT_SOURCE_DIR}/config/resolve_chain.cpp
    ${PROJECT_SOURCE_DIR}/config/thesis_syntax.cpp)
legik_add_fuzzer(fuzz_config SOURCES fuzz_config.cpp ${legik_fuzz_config_sources}
                 ${PROJECT_SOURCE_DIR}/server/server_config.cpp)
target_link_libraries(fuzz_config PRIVATE nlohmann_json::nlohmann_json fmt::fmt legik::solver)

# WebSocket client messages: parsing, subscriptions, the replay source's controls, frame filtering.
legik_add_fuzzer(fuzz_client_messages SOURCES fuzz_client_messages.cpp
                 ${PROJECT_SOURCE_DIR}/server/client_messages.cpp
                 ${PROJECT_SOURCE_DIR}/server/switch_request.cpp
                 ${PROJECT_SOURCE_DIR}/server/subscription.cpp
                 ${PROJECT_SOURCE_DIR}/server/result_json.cpp
                 ${PROJECT_SOURCE_DIR}/server/replay_source.cpp
                 ${PROJECT_SOURCE_DIR}/server/metrics.cpp
                 ${legik_fuzz_config_sources}
                 ${PROJECT_SOURCE_DIR}/protocol/trial.cpp)
target_link_libraries(fuzz_client_messages PRIVATE nlohmann_json::nlohmann_json fmt::fmt
                      Boost::headers Eigen3::Eigen Threads::Threads legik::solver)
target_compile_definitions(fuzz_client_messages PRIVATE BOOST_ASIO_NO_DEPRECATED)
