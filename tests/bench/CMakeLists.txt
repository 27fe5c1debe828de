find_package(benchmark REQUIRED)
# Benchmarks are added here by each component: legik_add_bench(name SOURCES ... LIBS ...).
function(legik_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${B_LIBS})
  legik_target(${name})
endfunction()

legik_add_bench(bench_trc_synth SOURCES bench_trc_synth.cpp LIBS legik::solver)
target_compile_definitions(bench_trc_synth PRIVATE LEGIK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
legik_add_bench(bench_c3d SOURCES bench_c3d.cpp LIBS legik::protocol)
target_compile_definitions(bench_c3d PRIVATE LEGIK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
legik_add_bench(bench_natnet_parser SOURCES bench_natnet_parser.cpp LIBS legik::protocol)
target_compile_definitions(bench_natnet_parser PRIVATE
  LEGIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
legik_add_bench(bench_solvers SOURCES bench_solvers.cpp gait.cpp
                ${PROJECT_SOURCE_DIR}/tests/support/test_chains.cpp LIBS legik::solver)
legik_add_bench(gait_solves SOURCES gait_solves.cpp gait.cpp
                ${PROJECT_SOURCE_DIR}/tests/support/test_chains.cpp LIBS legik::solver)

# Peer benchmark (benchmark-only dependency: Debian liborocos-kdl-dev).
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND)
  legik_add_bench(bench_kdl SOURCES bench_kdl.cpp gait.cpp
                  ${PROJECT_SOURCE_DIR}/tests/support/test_chains.cpp LIBS legik::solver)
  target_include_directories(bench_kdl SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(bench_kdl PRIVATE ${orocos_kdl_LIBRARIES})
else()
  message(STATUS "orocos_kdl not found: bench_kdl (the KDL peer benchmark) is not built")
endif()

# legikd's added latency with 1..64 WebSocket clients (a bench tool that starts legikd itself;
# its clients are a minimal RFC 6455 client of their own, one thread each).
add_executable(bench_latency bench_latency.cpp latency_client.cpp legikd_process.cpp loopback_floor.cpp)
target_include_directories(bench_latency PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_latency PRIVATE CLI11::CLI11 fmt::fmt Threads::Threads)
target_compile_definitions(bench_latency PRIVATE LEGIK_LEGIKD_PATH="$<TARGET_FILE:legikd>")
add_dependencies(bench_latency legikd)
legik_target(bench_latency)

# The platform floor under bench_latency: one message fanned out to N loopback TCP connections
# by a bare sender (no legikd), kernel receive timestamps at the receiver.
add_executable(bench_loopback bench_loopback.cpp loopback_floor.cpp)
target_include_directories(bench_loopback PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_loopback PRIVATE CLI11::CLI11 Threads::Threads)
legik_target(bench_loopback)

# Solve time and iterations of every model x variant x algorithm on real trials, chains built as
# `legik bench` builds them (docs/benchmarks.md, "Real trials").
add_executable(bench_real_trials bench_real_trials.cpp)
target_include_directories(bench_real_trials PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_real_trials PRIVATE legik::config legik::protocol CLI11::CLI11 fmt::fmt)
legik_target(bench_real_trials)
# Several subjects in one stream (issue 16): legikd's SubjectSolver on N copies of real trials.
add_executable(bench_subjects bench_subjects.cpp)
target_include_directories(bench_subjects PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_subjects PRIVATE legik::server CLI11::CLI11 fmt::fmt)
legik_target(bench_subjects)
# Through-NATS added latency (issue 17): nats-server and legikd as children, the same clients
# as bench_latency speaking WebSocket to legikd and the NATS text protocol to the broker.
add_executable(bench_nats bench_nats.cpp latency_client.cpp legikd_process.cpp)
target_include_directories(bench_nats PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_nats PRIVATE CLI11::CLI11 fmt::fmt Threads::Threads)
target_compile_definitions(bench_nats PRIVATE LEGIK_LEGIKD_PATH="$<TARGET_FILE:legikd>")
add_dependencies(bench_nats legikd)
legik_target(bench_nats)
# The frame message's JSON serialisation (server/result_json.cpp), on the path to the first send.
legik_add_bench(bench_frame_json SOURCES bench_frame_json.cpp LIBS legik::server)
