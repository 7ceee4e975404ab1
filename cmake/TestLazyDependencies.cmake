# ctest abi.lazy_dependencies (cmake -P): libprobetool.so does not link OpenCV's imgcodecs or
# videoio (with ~200 libraries behind them, most of a process's start-up); they load on first
# use from libprobetool_cvio.so (native/core/include/core/opencv_io.hpp), which must exist.
execute_process(COMMAND ${READELF} -d ${LIBRARY} OUTPUT_VARIABLE dynamic RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "readelf -d ${LIBRARY} failed (${rc})")
endif()
foreach(heavy libopencv_imgcodecs libopencv_videoio)
  if(dynamic MATCHES "NEEDED[^\n]*${heavy}")
    message(FATAL_ERROR "${LIBRARY} links ${heavy} at load: call it through core/opencv_io.hpp (pt::cvio) instead")
  endif()
endforeach()
if(NOT EXISTS ${MODULE})
  message(FATAL_ERROR "${MODULE}: missing (target probetool_cvio)")
endif()
