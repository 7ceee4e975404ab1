# One folder per pipeline stage, each a static library with include/<stage>/, src/, tests/.
# Only libprobetool.so (abi/) is shipped; the stages are linked into it.
function(probetool_stage name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(pt_${name} STATIC ${ARG_SOURCES})
  target_include_directories(pt_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${name}/include)
  target_link_libraries(pt_${name} PUBLIC ${ARG_DEPS})
  # Warnings only: the optimisation level is the build type's (Debug, Release, RelWithDebInfo).
  target_compile_options(pt_${name} PRIVATE -Wall -Wextra)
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
  core/src/json.cpp core/src/rig.cpp core/src/pose.cpp core/src/edge_search.cpp core/src/atomic_file.cpp
  core/src/opencv_io.cpp core/src/number.cpp core/src/rgb8.cpp
  DEPS probetool_opencv Threads::Threads nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# OpenCV's image codecs and video I/O as a module core loads on first use (core/opencv_io.hpp),
# beside libprobetool.so and the test programs; built with anything that links core.
add_library(probetool_cvio MODULE core/src/opencv_io_module.cpp)
target_include_directories(probetool_cvio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(probetool_cvio PRIVATE probetool_opencv_io)
target_link_options(probetool_cvio PRIVATE ${PROBETOOL_SHARED_LINK_CHECK})
set_target_properties(probetool_cvio PROPERTIES PREFIX "lib" OUTPUT_NAME probetool_cvio
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/native CXX_VISIBILITY_PRESET hidden)
add_dependencies(pt_core probetool_cvio)
# Programs of the build tree (tests, benchmarks, fuzzers) find the module where it was built.
set_source_files_properties(core/src/opencv_io.cpp PROPERTIES
  COMPILE_DEFINITIONS PROBETOOL_CVIO_BUILD_PATH="${PROJECT_BINARY_DIR}/native/libprobetool_cvio.so")
probetool_stage(imageio SOURCES imageio/src/imageio.cpp imageio/src/photo.cpp
  DEPS pt_core OpenEXR::OpenEXR PkgConfig::EXIV2 PkgConfig::LIBRAW PkgConfig::LIBTIFF PkgConfig::LIBJPEG)
probetool_stage(camera SOURCES camera/src/camera_model.cpp
  DEPS pt_core probetool_mrcal)
probetool_stage(lighting SOURCES lighting/src/sh.cpp lighting/src/diffuse.cpp lighting/src/glossy.cpp
  lighting/src/lights.cpp lighting/src/lighting_json.cpp lighting/src/near_field.cpp
  DEPS pt_core)
probetool_stage(marker SOURCES marker/src/marker.cpp marker/src/tag_family.cpp marker/src/tag_pattern.cpp
  DEPS pt_core pt_camera PkgConfig::APRILTAG)
probetool_stage(sphere SOURCES sphere/src/sphere.cpp
  DEPS pt_core pt_camera)
probetool_stage(studio SOURCES studio/src/studio.cpp
  studio/src/sequence.cpp studio/src/board.cpp studio/src/studio_source.cpp
  DEPS pt_core pt_imageio pt_camera pt_lighting pt_marker pt_capture PkgConfig::APRILTAG)
probetool_stage(unwrap SOURCES unwrap/src/unwrap.cpp
  DEPS pt_core pt_camera)
probetool_stage(capture SOURCES capture/src/capture.cpp
  DEPS pt_core pt_imageio pt_camera)
probetool_stage(probe SOURCES probe/src/accumulator.cpp probe/src/sphere_map.cpp probe/src/probe.cpp
  probe/src/stages.cpp probe/src/exposure_control.cpp probe/src/live_probe.cpp probe/src/bracket_merge.cpp
  probe/src/two_camera.cpp
  DEPS pt_core pt_camera pt_unwrap pt_marker pt_sphere pt_lighting pt_hdr pt_capture)
probetool_stage(calibration SOURCES calibration/src/intrinsics.cpp calibration/src/sphere.cpp
  calibration/src/sphere_frames.cpp calibration/src/targets.cpp calibration/src/reflectance.cpp
  calibration/src/rig_camera.cpp
  DEPS pt_core pt_camera pt_imageio pt_marker pt_sphere pt_hdr probetool_mrcal Ceres::ceres nlohmann_json::nlohmann_json
  PkgConfig::APRILTAG)
probetool_stage(hdr SOURCES hdr/src/calibrate.cpp hdr/src/merge.cpp hdr/src/clipped.cpp hdr/src/io.cpp
  DEPS pt_core pt_imageio pt_camera pt_unwrap pt_lighting probetool_opencv)
probetool_stage(ball SOURCES ball/src/find.cpp ball/src/process.cpp
  DEPS pt_core pt_imageio pt_camera pt_sphere pt_unwrap pt_hdr pt_lighting probetool_opencv)
set(PROBETOOL_STAGES core imageio camera lighting marker sphere studio unwrap capture probe calibration hdr ball)
include(ProbeToolGraph)
probetool_check_simulation_on_top()

# The shipped plugin: the C ABI over the stages.
# The ABI in one file per section of probetool.h (abi/src/abi_<section>.cpp), sharing abi_internal.hpp.
file(GLOB abi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/abi/src/*.cpp)
add_library(probetool SHARED ${abi_sources})
add_library(ProbeTool::probetool ALIAS probetool)
target_include_directories(probetool PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(probetool PRIVATE PROBETOOL_BUILDING)
list(TRANSFORM PROBETOOL_STAGES PREPEND pt_ OUTPUT_VARIABLE stage_libraries)
target_link_libraries(probetool PRIVATE ${stage_libraries})
target_link_options(probetool PRIVATE ${PROBETOOL_SHARED_LINK_CHECK} -Wl,--exclude-libs,ALL)
set_target_properties(probetool PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/native
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

if(PROBETOOL_FUZZ)
  add_subdirectory(fuzz)
endif()

if(PROBETOOL_TESTS)
  # Shared test helpers: where the fixtures and the HDRIs are.
  add_library(pt_testing INTERFACE)
  target_include_directories(pt_testing INTERFACE ${PROJECT_SOURCE_DIR}/tests/native)
  # Scratch files under the build tree: two checkouts testing at once never share a folder.
  target_compile_definitions(pt_testing INTERFACE PROBETOOL_TEST_SCRATCH="${PROJECT_BINARY_DIR}/test-scratch")
  foreach(stage ${PROBETOOL_STAGES})
    probetool_stage_tests(${stage})
  endforeach()
  # Suites that film their cases with the studio.
  target_link_libraries(pt_unwrap_tests PRIVATE pt_studio pt_lighting)
  target_link_libraries(pt_lighting_tests PRIVATE pt_imageio pt_studio pt_unwrap)
  target_link_libraries(pt_marker_tests PRIVATE pt_studio)
  target_link_libraries(pt_sphere_tests PRIVATE pt_studio pt_marker pt_unwrap)
  target_link_libraries(pt_calibration_tests PRIVATE pt_studio)
  target_link_libraries(pt_hdr_tests PRIVATE pt_studio)
  target_link_libraries(pt_probe_tests PRIVATE pt_studio)
  target_link_libraries(pt_capture_tests PRIVATE pt_studio)
  target_link_libraries(pt_ball_tests PRIVATE pt_studio)
  # Suites that write their own images or videos with OpenCV (the stages load it as a module).
  target_link_libraries(pt_imageio_tests PRIVATE probetool_opencv_io)
  target_link_libraries(pt_capture_tests PRIVATE probetool_opencv_io)
  target_link_libraries(pt_ball_tests PRIVATE probetool_opencv_io)
  target_link_libraries(pt_probe_tests PRIVATE probetool_opencv_io)  # map_change_test: JPEG in memory
  # The ABI suite links the shipped library only, as a user would.
  file(GLOB abi_test_sources ${CMAKE_CURRENT_SOURCE_DIR}/abi/tests/*_test.cpp)
  add_executable(pt_abi_tests ${abi_test_sources})
  target_link_libraries(pt_abi_tests PRIVATE probetool pt_testing GTest::gtest_main)
  gtest_discover_tests(pt_abi_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
  find_program(PROBETOOL_READELF NAMES readelf REQUIRED)
  add_test(NAME abi.lazy_dependencies
    COMMAND ${CMAKE_COMMAND} -DREADELF=${PROBETOOL_READELF} -DLIBRARY=$<TARGET_FILE:probetool>
            -DMODULE=$<TARGET_FILE:probetool_cvio> -P ${PROJECT_SOURCE_DIR}/cmake/TestLazyDependencies.cmake)
endif()

if(PROBETOOL_BENCHMARKS)
  find_package(benchmark REQUIRED)
  # A Google Benchmark program over some stages (native/bench/<source>).
  function(probetool_bench name source)
    add_executable(${name} bench/${source})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/native)
    # Scratch files under the build tree, as the tests' (never a fixed folder under /tmp).
    target_compile_definitions(${name} PRIVATE PROBETOOL_TEST_SCRATCH="${PROJECT_BINARY_DIR}/bench-scratch")
    target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  endfunction()
  probetool_bench(pt_bench studio_unwrap_bench.cpp pt_studio pt_unwrap)
  probetool_bench(pt_marker_bench marker_bench.cpp pt_studio pt_marker pt_sphere)
  probetool_bench(pt_probe_bench probe_bench.cpp pt_probe pt_studio)
  probetool_bench(pt_lighting_bench lighting_bench.cpp pt_lighting pt_imageio)
  probetool_bench(pt_calibration_bench calibration_bench.cpp pt_calibration pt_studio)
  probetool_bench(pt_hdr_bench hdr_bench.cpp pt_hdr pt_studio)
  probetool_bench(pt_ball_bench ball_bench.cpp pt_ball pt_studio probetool_opencv_io)
  # The one bench (`probetool bench`): every stage's speed against accuracy, the stability
  # map and the model choices, as one JSON file; plain C++ (no Google Benchmark, no ABI).
  add_executable(pt_bench_suite bench/bench_suite.cpp)
  target_include_directories(pt_bench_suite PRIVATE ${PROJECT_SOURCE_DIR}/tests/native)
  target_link_libraries(pt_bench_suite PRIVATE pt_probe pt_ball pt_calibration pt_hdr pt_lighting pt_imageio pt_studio pt_marker
                        pt_sphere pt_unwrap probetool_opencv_io)
endif()
