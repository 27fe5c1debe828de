# legik_solver: leg models, IK algorithms and metrics. Depends on Eigen and protocol's value types.
file(GLOB legik_solver_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(legik_solver STATIC ${legik_solver_sources})
add_library(legik::solver ALIAS legik_solver)
target_include_directories(legik_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(legik_solver PUBLIC legik::protocol Eigen3::Eigen)
target_compile_features(legik_solver PUBLIC cxx_std_20)
legik_target(legik_solver)
