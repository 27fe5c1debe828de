# legik_solver: leg models, IK algorithms and metrics. Depends on Eigen and protocol's value types.
file(GLOB legik_solver_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The marker protocols (config/marker_sets/*.json) are compiled in: see marker_sets.hpp.
file(GLOB legik_marker_set_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/marker_sets/*.json)
set(legik_marker_sets_cpp ${CMAKE_CURRENT_BINARY_DIR}/marker_set_files.cpp)
add_custom_command(OUTPUT ${legik_marker_sets_cpp}
                   COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/config/marker_sets -DGLOB=*.json
                           -DOUTPUT=${legik_marker_sets_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
                   DEPENDS ${legik_marker_set_files} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
                           ${PROJECT_SOURCE_DIR}/cmake/embed_common.cmake
                   COMMENT "Embedding the marker protocols (config/marker_sets)" VERBATIM)
# Its own library, so that the tests that compile the solver sources themselves (test_no_alloc)
# link the same embedded files.
add_library(legik_marker_set_files STATIC ${legik_marker_sets_cpp})
target_compile_features(legik_marker_set_files PUBLIC cxx_std_20)
add_library(legik_solver STATIC ${legik_solver_sources})
add_library(legik::solver ALIAS legik_solver)
target_include_directories(legik_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_solver PUBLIC legik::protocol Eigen3::Eigen legik_marker_set_files
                      PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(legik_solver PUBLIC cxx_std_20)
legik_target(legik_solver)
