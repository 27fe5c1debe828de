# Per-target build options, applied to our own targets only (never to dependencies).

function(legik_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual
                                           -Wimplicit-fallthrough)
  # g++ 12 at -O3 reports -Wrestrict/-Wmaybe-uninitialized false positives inside libstdc++'s
  # std::string (GCC bugs 105329, 105651); keep them visible but not fatal.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-error=restrict -Wno-error=maybe-uninitialized)
  endif()
  if(LEGIK_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(legik_enable_sanitizers target)
  if(LEGIK_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all
                                             -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    # Lets a test scale its work to a -O0 sanitizer build (e.g. the real-trial matrix's subset).
    target_compile_definitions(${target} PRIVATE LEGIK_SANITIZED_BUILD=1)
  endif()
endfunction()

# legik_target(name): the options every target of ours gets.
function(legik_target target)
  legik_set_warnings(${target})
  legik_enable_sanitizers(${target})
endfunction()
