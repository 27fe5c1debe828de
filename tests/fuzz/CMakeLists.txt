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
