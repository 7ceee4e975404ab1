# One folder per pipeline stage, each a static library with include/<stage>/, src/, tests/.
# Only libprobetool.so (abi/) is shipped; the stages are linked into it.
function(probetool_stage name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(pt_${name} STATIC ${ARG_SOURCES})
  target_include_directories(pt_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${name}/include)
  target_link_libraries(pt_${name} PUBLIC ${ARG_DEPS})
  target_compile_options(pt_${name} PRIVATE -Wall -Wextra -O2)
endfunction()

# A GoogleTest suite of one stage, registered with ctest.
function(probetool_stage_tests name)
  if(PROBETOOL_TESTS)
    file(GLOB test_sources ${CMAKE_CURRENT_SOURCE_DIR}/${name}/tests/*_test.cpp)
    if(test_sources)
      add_executable(pt_${name}_tests ${test_sources})
      target_link_libraries(pt_${name}_tests PRIVATE pt_${name} pt_testing GTest::gtest_main)
      gtest_discover_tests(pt_${name}_tests
        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
        PROPERTIES ENVIRONMENT "PROBETOOL_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
        DISCOVERY_TIMEOUT 60)
    endif()
  endif()
endfunction()

probetool_stage(core SOURCES core/src/envmap.cpp core/src/parallel.cpp core/src/response.cpp
  core/src/json.cpp core/src/rig.cpp core/src/pose.cpp
  DEPS probetool_opencv Threads::Threads nlohmann_json::nlohmann_json)
probetool_stage(imageio SOURCES imageio/src/imageio.cpp
  DEPS pt_core OpenEXR::OpenEXR)
probetool_stage(camera SOURCES camera/src/camera_model.cpp
  DEPS pt_core probetool_mrcal)
probetool_stage(lighting SOURCES lighting/src/sh.cpp
  DEPS pt_core)
probetool_stage(studio SOURCES studio/src/studio.cpp studio/src/tag_texture.cpp
  studio/src/sequence.cpp
  DEPS pt_core pt_imageio pt_camera pt_lighting PkgConfig::APRILTAG)
probetool_stage(unwrap SOURCES unwrap/src/unwrap.cpp
  DEPS pt_core pt_camera)
probetool_stage(hdr SOURCES hdr/src/calibrate.cpp hdr/src/merge.cpp hdr/src/clipped.cpp hdr/src/io.cpp
  DEPS pt_core pt_imageio pt_camera pt_unwrap pt_lighting probetool_opencv)

# The shipped plugin: the C ABI over the stages.
add_library(probetool SHARED abi/src/probetool_abi.cpp)
target_include_directories(probetool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(probetool PRIVATE PROBETOOL_BUILDING)
target_link_libraries(probetool PRIVATE pt_core pt_imageio pt_camera pt_lighting pt_studio pt_unwrap pt_hdr)
target_link_options(probetool PRIVATE -Wl,--no-undefined -Wl,--exclude-libs,ALL)
set_target_properties(probetool PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/native
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

if(PROBETOOL_TESTS)
  # Shared test helpers: where the fixtures and the HDRIs are.
  add_library(pt_testing INTERFACE)
  target_include_directories(pt_testing INTERFACE ${PROJECT_SOURCE_DIR}/tests/native)
  foreach(stage core imageio camera lighting studio unwrap hdr)
    probetool_stage_tests(${stage})
  endforeach()
  target_link_libraries(pt_unwrap_tests PRIVATE pt_studio pt_lighting)
  target_link_libraries(pt_lighting_tests PRIVATE pt_imageio)
  target_link_libraries(pt_hdr_tests PRIVATE pt_studio)
  # The ABI suite links the shipped library only, as a user would.
  add_executable(pt_abi_tests abi/tests/abi_test.cpp abi/tests/hdr_abi_test.cpp)
  target_link_libraries(pt_abi_tests PRIVATE probetool pt_testing GTest::gtest_main)
  gtest_discover_tests(pt_abi_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endif()

if(PROBETOOL_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(pt_bench bench/studio_unwrap_bench.cpp)
  target_include_directories(pt_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/native)
  target_link_libraries(pt_bench PRIVATE pt_studio pt_unwrap benchmark::benchmark)
  add_executable(pt_hdr_bench bench/hdr_bench.cpp)
  target_include_directories(pt_hdr_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/native)
  target_link_libraries(pt_hdr_bench PRIVATE pt_hdr pt_studio benchmark::benchmark)
endif()
