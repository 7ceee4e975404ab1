# libFuzzer targets, one per loader (docs/reliability.md#fuzzing). Configured with
# -DPROBETOOL_FUZZ=ON under Clang; the seed corpora are in corpus/<target>/.
function(probetool_fuzz_target name source)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

probetool_fuzz_target(fuzz_rig_json fuzz_rig_json.cpp pt_core)
probetool_fuzz_target(fuzz_frames_json fuzz_frames_json.cpp pt_capture pt_hdr pt_imageio)
probetool_fuzz_target(fuzz_response_json fuzz_response_json.cpp pt_hdr)
probetool_fuzz_target(fuzz_lighting_json fuzz_lighting_json.cpp pt_lighting)
probetool_fuzz_target(fuzz_poses_json fuzz_poses_json.cpp pt_capture)
probetool_fuzz_target(fuzz_cameramodel fuzz_cameramodel.cpp pt_camera)
# One image target per format: the same code, named and seeded as that format.
foreach(format exr png jpeg tiff dng hdr)
  set(extension .${format})
  if(format STREQUAL "jpeg")
    set(extension .jpg)
  elseif(format STREQUAL "tiff")
    set(extension .tif)
  endif()
  probetool_fuzz_target(fuzz_${format} fuzz_image.cpp pt_imageio)
  target_compile_definitions(fuzz_${format} PRIVATE PROBETOOL_FUZZ_EXTENSION="${extension}")
endforeach()

# Writes the seed corpora (small valid files of each format) into corpus/; run by hand when a
# format changes: build-fuzz/fuzz/make_fuzz_seeds native/fuzz/corpus
add_executable(make_fuzz_seeds make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE pt_core pt_imageio pt_camera pt_hdr pt_lighting pt_capture probetool_opencv_io)
set_target_properties(make_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
