# ctest architecture.doc (cmake -P): every folder under native/ (a stage, the ABI, the
# benchmarks, the public header) has its line in docs/architecture.md, so the page stays true
# when a stage is added.
file(READ ${SOURCE_DIR}/docs/architecture.md doc)
file(GLOB entries RELATIVE ${SOURCE_DIR}/native ${SOURCE_DIR}/native/*)
set(missing "")
foreach(entry ${entries})
  if(IS_DIRECTORY ${SOURCE_DIR}/native/${entry} AND NOT entry STREQUAL "include")
    string(FIND "${doc}" "| `native/${entry}` |" at)
    if(at EQUAL -1)
      list(APPEND missing native/${entry})
    endif()
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "docs/architecture.md has no table line (| `native/NAME` | ...) for: ${missing}")
endif()
