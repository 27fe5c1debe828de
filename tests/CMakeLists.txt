find_package(GTest REQUIRED)
include(GoogleTest)

add_library(legik_test_support STATIC support/test_data.cpp)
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
legik_add_test(test_c3d_conformance SOURCES protocol/test_c3d_conformance.cpp
               LIBS legik::protocol nlohmann_json::nlohmann_json)
legik_add_test(test_c3d_roundtrip SOURCES protocol/test_c3d_roundtrip.cpp LIBS legik::protocol)
legik_add_test(test_c3d_bad_input SOURCES protocol/test_c3d_bad_input.cpp LIBS legik::protocol)
legik_add_test(test_c3d_trial SOURCES protocol/test_c3d_trial.cpp LIBS legik::protocol)
legik_add_test(test_trc_reader SOURCES protocol/test_trc_reader.cpp LIBS legik::protocol nlohmann_json::nlohmann_json)
legik_add_test(test_load_trial SOURCES protocol/test_load_trial.cpp LIBS legik::protocol)
legik_add_test(test_synthetic_trial SOURCES solver/test_synthetic_trial.cpp LIBS legik::solver)
legik_add_test(test_synthetic_c3d SOURCES solver/test_synthetic_c3d.cpp LIBS legik::solver)
add_dependencies(test_synthetic_c3d legik)
legik_add_test(test_marker_sets SOURCES solver/test_marker_sets.cpp LIBS legik::solver)
legik_add_test(test_metrics SOURCES solver/test_metrics.cpp LIBS legik::solver)
legik_add_test(test_leg_model SOURCES solver/test_leg_model.cpp LIBS legik::solver)
legik_add_test(test_knee_bend SOURCES solver/test_knee_bend.cpp LIBS legik::solver)
legik_add_test(test_leg_accuracy SOURCES solver/test_leg_accuracy.cpp LIBS legik::solver legik::protocol)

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
               LIBS legik::protocol Eigen3::Eigen)
target_compile_definitions(test_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_no_alloc PRIVATE -UNDEBUG)
legik_add_test(test_leg_no_alloc SOURCES solver/test_leg_no_alloc.cpp support/alloc_guard.cpp
               ${legik_no_alloc_solver_sources} LIBS legik::protocol Eigen3::Eigen)
target_compile_definitions(test_leg_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_leg_no_alloc PRIVATE -UNDEBUG)
