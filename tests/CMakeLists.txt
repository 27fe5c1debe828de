find_package(GTest REQUIRED)
include(GoogleTest)

add_library(legik_test_support STATIC support/test_data.cpp support/run_cli.cpp)
target_include_directories(legik_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_test_support PUBLIC GTest::gtest)
target_compile_definitions(legik_test_support PRIVATE
  LEGIK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LEGIK_CLI_PATH="$<TARGET_FILE:legik>"
  LEGIK_SCRATCH_DIR="${CMAKE_CURRENT_BINARY_DIR}/scratch")
legik_target(legik_test_support)

# legik_add_test(name SOURCES a.cpp ... LIBS lib ...): one gtest executable per unit.
function(legik_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE legik_test_support GTest::gtest_main ${T_LIBS})
  legik_target(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

legik_add_test(test_trial SOURCES protocol/test_trial.cpp LIBS legik::protocol)
legik_add_test(test_natnet_parser SOURCES protocol/test_natnet_parser.cpp LIBS legik::protocol)
legik_add_test(test_natnet_encoder SOURCES protocol/test_natnet_encoder.cpp LIBS legik::protocol)
legik_add_test(test_natnet_stream SOURCES protocol/test_natnet_stream.cpp LIBS legik::protocol)
legik_add_test(test_natnet_roundtrip SOURCES protocol/test_natnet_roundtrip.cpp LIBS legik::protocol)
legik_add_test(test_natnet_errors SOURCES protocol/test_natnet_errors.cpp LIBS legik::protocol)
legik_add_test(test_byte_reader SOURCES protocol/test_byte_reader.cpp LIBS legik::protocol)
legik_add_test(test_osc_writer SOURCES protocol/test_osc_writer.cpp LIBS legik::protocol)
legik_add_test(test_c3d_conformance SOURCES protocol/test_c3d_conformance.cpp
               LIBS legik::protocol nlohmann_json::nlohmann_json)
legik_add_test(test_c3d_roundtrip SOURCES protocol/test_c3d_roundtrip.cpp LIBS legik::protocol)
legik_add_test(test_c3d_bad_input SOURCES protocol/test_c3d_bad_input.cpp LIBS legik::protocol)
legik_add_test(test_c3d_trial SOURCES protocol/test_c3d_trial.cpp LIBS legik::protocol)
legik_add_test(test_trc_reader SOURCES protocol/test_trc_reader.cpp LIBS legik::protocol nlohmann_json::nlohmann_json)
legik_add_test(test_load_trial SOURCES protocol/test_load_trial.cpp LIBS legik::protocol)
legik_add_test(test_subjects SOURCES protocol/test_subjects.cpp LIBS legik::protocol)
legik_add_test(test_cli_inspect SOURCES tools/test_cli_inspect.cpp
               LIBS legik::protocol nlohmann_json::nlohmann_json)
add_dependencies(test_cli_inspect legik)
legik_add_test(test_cli_subjects SOURCES tools/test_cli_subjects.cpp LIBS legik::protocol nlohmann_json::nlohmann_json)
add_dependencies(test_cli_subjects legik)
legik_add_test(test_synthetic_trial SOURCES solver/test_synthetic_trial.cpp LIBS legik::solver)
legik_add_test(test_synthetic_c3d SOURCES solver/test_synthetic_c3d.cpp LIBS legik::solver)
add_dependencies(test_synthetic_c3d legik)
legik_add_test(test_c3d_quirks SOURCES protocol/test_c3d_quirks.cpp LIBS legik::protocol)
legik_add_test(test_chain_config SOURCES config/test_chain_config.cpp LIBS legik::config)
target_compile_definitions(test_chain_config PRIVATE LEGIK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
legik_add_test(test_thesis_syntax SOURCES config/test_thesis_syntax.cpp LIBS legik::config)
legik_add_test(test_solve_outputs SOURCES tools/test_solve_outputs.cpp LIBS legik::tools)
legik_add_test(test_cli_solve SOURCES tools/test_cli_solve.cpp LIBS legik::protocol nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_solve PRIVATE LEGIK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           LEGIK_SAMPLE_TRIAL="${LEGIK_SAMPLE_TRIAL}")
add_dependencies(test_cli_solve legik legik_sample)
legik_add_test(test_cli_solve_errors SOURCES tools/test_cli_solve_errors.cpp LIBS legik::protocol)
target_compile_definitions(test_cli_solve_errors PRIVATE LEGIK_SAMPLE_TRIAL="${LEGIK_SAMPLE_TRIAL}")
add_dependencies(test_cli_solve_errors legik legik_sample)
legik_add_test(test_bench_table SOURCES tools/test_bench_table.cpp LIBS legik::tools)
legik_add_test(test_cli_bench SOURCES tools/test_cli_bench.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_bench PRIVATE LEGIK_SAMPLE_TRIAL="${LEGIK_SAMPLE_TRIAL}")
add_dependencies(test_cli_bench legik legik_sample)
legik_add_test(test_cli_report SOURCES tools/test_cli_report.cpp)
target_compile_definitions(test_cli_report PRIVATE LEGIK_SAMPLE_TRIAL="${LEGIK_SAMPLE_TRIAL}")
add_dependencies(test_cli_report legik legik_sample)
legik_add_test(test_marker_sets SOURCES solver/test_marker_sets.cpp LIBS legik::solver)
legik_add_test(test_marker_protocols SOURCES solver/test_marker_protocols.cpp LIBS legik::solver)
legik_add_test(test_metrics SOURCES solver/test_metrics.cpp LIBS legik::solver)
legik_add_test(test_leg_model SOURCES solver/test_leg_model.cpp LIBS legik::solver)
legik_add_test(test_knee_bend SOURCES solver/test_knee_bend.cpp LIBS legik::solver)
legik_add_test(test_bone_model SOURCES solver/test_bone_model.cpp support/alloc_guard.cpp LIBS legik::solver)
legik_add_test(test_leg_accuracy SOURCES solver/test_leg_accuracy.cpp LIBS legik::solver legik::protocol)
legik_add_test(test_leg_models_auto SOURCES solver/test_leg_models_auto.cpp LIBS legik::solver legik::protocol legik::config)
legik_add_test(test_cluster_model SOURCES solver/test_cluster_model.cpp LIBS legik::solver legik::protocol legik::config)

add_library(legik_test_chains STATIC support/test_chains.cpp solver/conformance_support.cpp)
target_include_directories(legik_test_chains PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_test_chains PUBLIC legik::solver GTest::gtest)
legik_target(legik_test_chains)
legik_add_test(test_solver_conformance SOURCES solver/test_solver_conformance.cpp
               LIBS legik_test_chains)
legik_add_test(test_rigid_fit SOURCES solver/test_rigid_fit.cpp LIBS legik::solver)

# The no-allocation test compiles the solver sources itself, with Eigen's runtime malloc check and
# asserts enabled (NDEBUG off) so that any Eigen heap allocation aborts it.
file(GLOB legik_no_alloc_solver_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/solver/*.cpp)
legik_add_test(test_no_alloc SOURCES solver/test_no_alloc.cpp support/alloc_guard.cpp
               support/test_chains.cpp ${legik_no_alloc_solver_sources}
               LIBS legik::protocol Eigen3::Eigen legik_marker_set_files nlohmann_json::nlohmann_json)
target_compile_definitions(test_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_no_alloc PRIVATE -UNDEBUG)
legik_add_test(test_cmd_natnet SOURCES tools/test_cmd_natnet.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_cmd_natnet legik)
legik_add_test(test_natnet_sim SOURCES tools/test_natnet_sim.cpp
               LIBS legik::protocol legik::solver nlohmann_json::nlohmann_json)
target_compile_definitions(test_natnet_sim PRIVATE LEGIK_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_natnet_sim legik)
legik_add_test(test_natnet_client SOURCES server/test_natnet_client.cpp LIBS legik::server)
legik_add_test(test_natnet_source SOURCES server/test_natnet_source.cpp support/alloc_guard.cpp
               LIBS legik::server)
add_dependencies(test_natnet_source legik)
legik_add_test(test_natnet_no_alloc SOURCES protocol/test_natnet_no_alloc.cpp LIBS legik::protocol)
legik_add_test(test_natnet_trial SOURCES protocol/test_natnet_trial.cpp LIBS legik::protocol)
legik_add_test(test_leg_no_alloc SOURCES solver/test_leg_no_alloc.cpp support/alloc_guard.cpp
               ${legik_no_alloc_solver_sources} LIBS legik::protocol Eigen3::Eigen legik_marker_set_files
               nlohmann_json::nlohmann_json)
target_compile_definitions(test_leg_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_leg_no_alloc PRIVATE -UNDEBUG)
legik_add_test(test_cli_interactive SOURCES tools/test_cli_interactive.cpp LIBS legik::protocol)
add_dependencies(test_cli_interactive legik)
legik_add_test(test_result_json SOURCES server/test_result_json.cpp support/alloc_guard.cpp LIBS legik::server)
legik_add_test(test_subscription SOURCES server/test_subscription.cpp LIBS legik::server)
legik_add_test(test_server_metrics SOURCES server/test_metrics.cpp support/alloc_guard.cpp LIBS legik::server)
legik_add_test(test_server_config SOURCES server/test_server_config.cpp LIBS legik::server)
target_compile_definitions(test_server_config PRIVATE LEGIK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
legik_add_test(test_pipeline SOURCES server/test_pipeline.cpp LIBS legik::server)
legik_add_test(test_replay_source SOURCES server/test_replay_source.cpp LIBS legik::server)
# End-to-end: legikd on the synthetic source, checked by Debian's python3-websockets.
add_test(NAME e2e_legikd
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_legikd.py
                 $<TARGET_FILE:legikd> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_legikd)
set_tests_properties(e2e_legikd PROPERTIES TIMEOUT 90 LABELS e2e)
# VMC output decoded by liblo (Debian's python3-liblo), chain rebuilt from the Hips vs the WebSocket joints.
add_test(NAME e2e_vmc
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_vmc.py
                 $<TARGET_FILE:legikd> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_vmc)
set_tests_properties(e2e_vmc PROPERTIES TIMEOUT 60 LABELS e2e)
# legikd as a NatNet server (--natnet-server): a NatNet 3.1 client written in the test from
# docs/natnet-protocol.md, then `legik natnet listen` (our parser) against legikd at 4.1.
add_test(NAME e2e_natnet_server
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_natnet_server.py
                 $<TARGET_FILE:legikd> $<TARGET_FILE:legik> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_natnet_server)
set_tests_properties(e2e_natnet_server PROPERTIES TIMEOUT 90 LABELS e2e)
# The NATS output against Debian's nats-server, read with the NATS text protocol spoken in the test.
legik_add_test(test_nats_handoff SOURCES server/test_nats_handoff.cpp support/alloc_guard.cpp LIBS legik::server)
if(LEGIK_HAVE_NATS)
  add_test(NAME e2e_nats
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_nats.py
                   $<TARGET_FILE:legikd> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_nats)
  set_tests_properties(e2e_nats PROPERTIES TIMEOUT 90 LABELS e2e)
endif()
# WebSocket faults and start-up errors of a real legikd (tests/server/e2e_ws_faults.py, e2e_legikd_startup.py).
add_test(NAME e2e_ws_faults
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_ws_faults.py $<TARGET_FILE:legikd>
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_ws_faults $<$<BOOL:${LEGIK_SANITIZE}>:--sanitized>)
add_test(NAME e2e_legikd_startup
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_legikd_startup.py $<TARGET_FILE:legikd>
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_legikd_startup)
# The byte stream with direct writes and Beast's control-frame answers interleaved, and the keep-alive.
add_test(NAME e2e_ws_direct
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_ws_direct.py $<TARGET_FILE:legikd>
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_ws_direct)
set_tests_properties(e2e_ws_faults e2e_legikd_startup e2e_ws_direct PROPERTIES TIMEOUT 300 LABELS e2e)
add_test(NAME security_no_shell_outs
         COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/security/no_shell_outs.sh ${PROJECT_SOURCE_DIR})
legik_add_test(test_udp_publisher SOURCES server/test_udp_publisher.cpp LIBS legik::server)
# UDP JSON to a multicast group, in a network namespace of its own; exit 77 = skipped (no namespaces).
add_test(NAME e2e_udp_multicast
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_udp_multicast.py $<TARGET_FILE:legikd>
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_udp_multicast)
set_tests_properties(e2e_udp_multicast PROPERTIES TIMEOUT 90 LABELS e2e SKIP_RETURN_CODE 77)
legik_add_test(test_natnet_skeleton SOURCES server/test_natnet_skeleton.cpp LIBS legik::server)
legik_add_test(test_natnet_publisher SOURCES server/test_natnet_publisher.cpp support/alloc_guard.cpp
               LIBS legik::server)
legik_add_test(test_vmc_publisher SOURCES server/test_vmc_publisher.cpp support/alloc_guard.cpp LIBS legik::server)
legik_add_test(test_http_routes SOURCES server/test_http_routes.cpp LIBS legik::server)
legik_add_test(test_client_messages SOURCES server/test_client_messages.cpp LIBS legik::server)
legik_add_test(test_ws_publisher SOURCES server/test_ws_publisher.cpp support/alloc_guard.cpp LIBS legik::server)
legik_add_test(test_constraints SOURCES solver/test_constraints.cpp LIBS legik_test_chains)
legik_add_test(test_solver_behaviour SOURCES solver/test_solver_behaviour.cpp bench/gait.cpp
               LIBS legik_test_chains)
legik_add_test(test_solver_bounds SOURCES solver/test_solver_bounds.cpp LIBS legik_test_chains)
# The wire parsers of the latency benches' clients (bench_latency, bench_nats).
legik_add_test(test_latency_client SOURCES bench/test_latency_client.cpp bench/latency_client.cpp
               bench/legikd_process.cpp LIBS Threads::Threads legik::server)
legik_add_test(test_solver_switch SOURCES server/test_solver_switch.cpp LIBS legik::server)
legik_add_test(test_web_assets SOURCES server/test_web_assets.cpp LIBS legik::server)
# The dashboard in headless chromium (playwright-core from tests/web/node_modules); exit 77 = skipped.
# With the legik CLI it also replays two shared trials combined as two subjects.
add_test(NAME dashboard_browser
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/web/run.sh $<TARGET_FILE:legikd>
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch/dashboard_browser $<TARGET_FILE:legik>)
set_tests_properties(dashboard_browser PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS e2e)
legik_add_test(test_c3d_stream_writer SOURCES protocol/test_c3d_stream_writer.cpp LIBS legik::protocol)
legik_add_test(test_output_axes SOURCES server/test_output_axes.cpp LIBS legik::server)
legik_add_test(test_live_calibration SOURCES server/test_live_calibration.cpp support/alloc_guard.cpp
               LIBS legik::server)
legik_add_test(test_subject_solver SOURCES server/test_subject_solver.cpp support/alloc_guard.cpp
               LIBS legik::server)
# legikd's live NatNet source: natnet-sim -> legikd --natnet -> python3-websockets (issue 6), and
# the NatNet fault tests of issue 8 (garbage flood, emulator restarts). Loopback, ephemeral ports.
foreach(mode stream garbage restart multicast)
  add_test(NAME e2e_natnet_${mode}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_natnet.py
                   $<TARGET_FILE:legik> $<TARGET_FILE:legikd>
                   ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_natnet_${mode} ${mode})
  # multicast runs in a network namespace of its own; exit 77 = skipped (no namespaces here).
  set_tests_properties(e2e_natnet_${mode} PROPERTIES TIMEOUT 90 LABELS e2e SKIP_RETURN_CODE 77)
endforeach()
legik_add_test(test_recorder SOURCES server/test_recorder.cpp LIBS legik::server)
# End-to-end: legikd --record (SIGTERM, SIGKILL, bad paths, disk errors) and determinism against
# `legik solve`, checked with python3-websockets and an independent C3D reader (c3d_check.py).
add_test(NAME e2e_record
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_record.py
                 $<TARGET_FILE:legikd> $<TARGET_FILE:legik> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_record
                 ${PROJECT_SOURCE_DIR}/../shared/data)
set_tests_properties(e2e_record PROPERTIES TIMEOUT 240 LABELS e2e)
# Several people in one stream (issue 16): a two-subject recording through legikd's replay.
add_test(NAME e2e_subjects
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_subjects.py
                 $<TARGET_FILE:legikd> $<TARGET_FILE:legik> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_subjects
                 ${PROJECT_SOURCE_DIR}/../shared/data)
set_tests_properties(e2e_subjects PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77 LABELS e2e)
# ... and live: natnet-sim serving three assets (one appearing late, one vanishing, one unmatched).
add_test(NAME e2e_subjects_live
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/e2e_subjects_live.py
                 $<TARGET_FILE:legik> $<TARGET_FILE:legikd> ${CMAKE_CURRENT_BINARY_DIR}/scratch/e2e_subjects_live)
set_tests_properties(e2e_subjects_live PROPERTIES TIMEOUT 120 LABELS e2e)
