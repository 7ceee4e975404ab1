# ctest install.consumer (cmake -P): installs BUILD_DIR into SCRATCH/prefix, then builds
# SOURCE_DIR (a C program) against it with find_package(ProbeTool), runs it, and compiles
# it again with the flags of the installed probetool.pc. Any failing step fails the test.
function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${SCRATCH}/prefix)
file(REMOVE_RECURSE ${SCRATCH})
# A relocated prefix: the .pc file is written for CMAKE_INSTALL_PREFIX, so install there
# by configuring a copy would cost a rebuild; pkg-config gets the prefix as a variable instead.
run_step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --config ${CONFIG})
foreach(f include/probetool/probetool.h)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "the install has no ${f}")
  endif()
endforeach()
file(GLOB_RECURSE pc_files ${prefix}/*/probetool.pc)
file(GLOB_RECURSE config_files ${prefix}/*/ProbeToolConfig.cmake)
if(NOT pc_files OR NOT config_files)
  message(FATAL_ERROR "the install has no probetool.pc (${pc_files}) or ProbeToolConfig.cmake (${config_files})")
endif()

run_step("configuring the consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${SCRATCH}/consumer
  -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=${CONFIG})
run_step("building the consumer" ${CMAKE_COMMAND} --build ${SCRATCH}/consumer)
run_step("running the consumer" ${SCRATCH}/consumer/probetool_consumer)
message(STATUS "consumer (find_package): ${step_output}")

# pkg-config, with the prefix moved to where this test installed.
list(GET pc_files 0 pc_file)
get_filename_component(pc_dir ${pc_file} DIRECTORY)
set(ENV{PKG_CONFIG_PATH} ${pc_dir})
run_step("pkg-config --cflags --libs" pkg-config --define-variable=prefix=${prefix} --cflags --libs probetool)
string(STRIP "${step_output}" pc_flags)
separate_arguments(pc_flags UNIX_COMMAND "${pc_flags}")
get_filename_component(lib_dir ${pc_dir} DIRECTORY)
run_step("compiling with pkg-config's flags" cc ${SOURCE_DIR}/main.c ${pc_flags} -Wl,-rpath,${lib_dir} -o ${SCRATCH}/consumer_pc)
run_step("running the pkg-config build" ${SCRATCH}/consumer_pc)
message(STATUS "consumer (pkg-config): ${step_output}")
