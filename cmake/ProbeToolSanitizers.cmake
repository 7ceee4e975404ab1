# Sanitizer and fuzzing builds (docs/reliability.md). Both apply to every target of the build
# (stages, libprobetool.so, tests), so configure them in a build folder of their own:
#   -DPROBETOOL_SANITIZE=address,undefined   ASan + UBSan (GCC or Clang)
#   -DPROBETOOL_SANITIZE=thread              TSan (not together with address)
#   -DPROBETOOL_FUZZ=ON                      libFuzzer targets in native/fuzz (Clang only)
set(PROBETOOL_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")
option(PROBETOOL_FUZZ "Build the libFuzzer targets (Clang only)" OFF)

if(PROBETOOL_SANITIZE)
  if(PROBETOOL_SANITIZE MATCHES "thread" AND PROBETOOL_SANITIZE MATCHES "address")
    message(FATAL_ERROR "PROBETOOL_SANITIZE: thread and address cannot be combined")
  endif()
  # Line tables make the reports name the source line; UBSan stops at its first finding so
  # that ctest fails instead of printing and passing.
  add_compile_options(-fsanitize=${PROBETOOL_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PROBETOOL_SANITIZE})
  if(PROBETOOL_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_compile_options(-gline-tables-only)
    # One ASan runtime shared by libprobetool.so and whoever loads it (dotnet via LD_PRELOAD);
    # GCC links the shared runtime by default.
    if(PROBETOOL_SANITIZE MATCHES "address")
      add_link_options(-shared-libasan)
      # Clang's runtime lives outside the loader's path: the tests find it by rpath.
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-x86_64.so
        OUTPUT_VARIABLE PROBETOOL_ASAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
      get_filename_component(PROBETOOL_ASAN_RUNTIME_DIR ${PROBETOOL_ASAN_RUNTIME} DIRECTORY)
      add_link_options(-Wl,-rpath,${PROBETOOL_ASAN_RUNTIME_DIR})
    endif()
  else()
    add_compile_options(-g1)
  endif()
endif()

# The shared objects (libprobetool.so, libprobetool_cvio.so) are linked with every symbol
# resolved (-Wl,--no-undefined), except under Clang's TSan: Clang links the TSan runtime into
# executables only (its shared runtime crashes at start with Clang 14), so the libraries' __tsan_*
# calls are left for the test program's runtime to resolve when they are loaded.
set(PROBETOOL_SHARED_LINK_CHECK -Wl,--no-undefined)
if(PROBETOOL_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(PROBETOOL_SHARED_LINK_CHECK "")
endif()

if(PROBETOOL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PROBETOOL_FUZZ needs Clang (CC=clang CXX=clang++): libFuzzer is part of it")
  endif()
  # Coverage feedback from every stage; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
