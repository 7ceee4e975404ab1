# build/native/struct_layouts.json: every C struct of probetool.h with its sizeof and each
# field's offsetof, as this compiler lays them out (docs/formats.md#struct_layoutsjson). A
# generated C program prints it, so the managed mirrors are checked against the compiler,
# not against numbers typed into a test.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(probetool_header ${PROJECT_SOURCE_DIR}/native/include/probetool/probetool.h)
set(layouts_program ${PROJECT_BINARY_DIR}/native/struct_layouts.c)
set(layouts_json ${PROJECT_BINARY_DIR}/native/struct_layouts.json)
add_custom_command(OUTPUT ${layouts_program}
  COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/struct_layouts.py program ${probetool_header} ${layouts_program}
  DEPENDS ${probetool_header} ${PROJECT_SOURCE_DIR}/scripts/struct_layouts.py
  COMMENT "struct_layouts.c from probetool.h")
add_executable(pt_struct_layouts ${layouts_program})
add_custom_command(OUTPUT ${layouts_json}
  COMMAND pt_struct_layouts > ${layouts_json}
  DEPENDS pt_struct_layouts
  COMMENT "struct_layouts.json")
add_custom_target(pt_struct_layouts_json ALL DEPENDS ${layouts_json})

# The C# mirrors (managed/ProbeTool/Interop/Structs.g.cs) are generated from the same header
# and checked in; this test fails while they are stale (regenerate: `make mirrors`).
if(PROBETOOL_TESTS)
  add_test(NAME interop.mirrors_current
    COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/interop_mirrors.py --check ${probetool_header}
            ${PROJECT_SOURCE_DIR}/managed/ProbeTool/Interop/Structs.g.cs)
endif()
