# The studio makes test data; it sits at the top of the graph, above the stages it tests.
# Configuring fails when a production stage links it, directly or through another stage
# (only the plugin, the test suites and the benchmarks may). PROBETOOL_SIMULATION_STAGES
# names the stages that are simulation, not product.
set(PROBETOOL_SIMULATION_STAGES studio)

# Every target `target` links, transitively (LINK_LIBRARIES of targets, not of imported ones).
function(probetool_linked_targets target out_var)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue current)
    if(NOT TARGET ${current})
      continue()
    endif()
    get_target_property(type ${current} TYPE)
    if(type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(links ${current} INTERFACE_LINK_LIBRARIES)
    else()
      get_target_property(links ${current} LINK_LIBRARIES)
    endif()
    if(NOT links)
      continue()
    endif()
    foreach(link ${links})
      if(TARGET ${link} AND NOT link IN_LIST seen)
        list(APPEND seen ${link})
        list(APPEND queue ${link})
      endif()
    endforeach()
  endwhile()
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()

function(probetool_check_simulation_on_top)
  foreach(stage ${PROBETOOL_STAGES})
    if(stage IN_LIST PROBETOOL_SIMULATION_STAGES)
      continue()
    endif()
    probetool_linked_targets(pt_${stage} linked)
    foreach(simulation ${PROBETOOL_SIMULATION_STAGES})
      if(pt_${simulation} IN_LIST linked)
        message(FATAL_ERROR "pt_${stage} links pt_${simulation}: a production stage must not depend on the "
                            "simulation (it links: ${linked}). Move what it uses into a production stage "
                            "(docs/architecture.md).")
      endif()
    endforeach()
  endforeach()
endfunction()

if(PROBETOOL_TESTS)
  add_test(NAME architecture.doc
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/TestArchitectureDoc.cmake)
endif()
if(PROBETOOL_TESTS)
  add_test(NAME abi.file_sizes
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/TestAbiFileSizes.cmake)
endif()
