# `cmake --install`: the C header, libprobetool.so, a CMake package (find_package(ProbeTool),
# imported target ProbeTool::probetool) and probetool.pc. Only the plugin and its one header
# are installed; the stage libraries are linked into it and stay private.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS probetool EXPORT ProbeToolTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/native/include/probetool DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# OpenCV's codecs and video I/O, which libprobetool.so loads from its own folder on first use.
install(TARGETS probetool_cvio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

set(PROBETOOL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ProbeTool)
install(EXPORT ProbeToolTargets NAMESPACE ProbeTool:: DESTINATION ${PROBETOOL_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ProbeToolConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ProbeToolConfig.cmake INSTALL_DESTINATION ${PROBETOOL_CMAKE_DIR})
# The C ABI keeps old callers valid within a major version (struct_size, probetool.h).
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ProbeToolConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ProbeToolConfig.cmake ${PROJECT_BINARY_DIR}/ProbeToolConfigVersion.cmake
  DESTINATION ${PROBETOOL_CMAKE_DIR})

configure_file(${PROJECT_SOURCE_DIR}/cmake/probetool.pc.in ${PROJECT_BINARY_DIR}/probetool.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/probetool.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The installed tree works for a consumer: install into a scratch prefix, then configure,
# build and run a small C program there, once through find_package and once through pkg-config.
if(PROBETOOL_TESTS)
  add_test(NAME install.consumer
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/install/consumer
            -DSCRATCH=${PROJECT_BINARY_DIR}/test-scratch/install -DCONFIG=$<CONFIG>
            -P ${PROJECT_SOURCE_DIR}/cmake/TestInstall.cmake)
endif()
