# ctest abi.file_sizes (cmake -P): each file of the C ABI (native/abi/src) stays under 700
# lines, one file per section of probetool.h; a section that outgrows it is split again.
file(GLOB abi_files ${SOURCE_DIR}/native/abi/src/*)
set(too_long "")
foreach(f ${abi_files})
  file(STRINGS ${f} lines)
  list(LENGTH lines n)
  if(n GREATER 700)
    list(APPEND too_long "${f} (${n} lines)")
  endif()
endforeach()
if(too_long)
  message(FATAL_ERROR "C ABI files over 700 lines: ${too_long}")
endif()
