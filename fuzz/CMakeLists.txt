# One libFuzzer binary per parser: fuzz_<target>, seeds in fuzz/seeds/<target>,
# the targets listed in targets.txt (the Makefile's fuzz target reads it too).
# UBSan does not recover (CGRID_FUZZ's flags): any report is a crash.
file(STRINGS targets.txt fuzz_targets REGEX "^[a-z0-9_]+$")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS targets.txt)
foreach(t ${fuzz_targets})
  string(TOUPPER ${t} T)
  add_executable(fuzz_${t} fuzz_parsers.c)
  target_compile_definitions(fuzz_${t} PRIVATE FUZZ_${T} FUZZ_TARGET="${t}")
  target_link_libraries(fuzz_${t} PRIVATE cgrid_static ${MATH_LIB})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
# The CGNS seeds come from libcgns itself (fuzz/seeds/cgns holds its output).
add_executable(make_cgns_seeds make_cgns_seeds.c)
target_include_directories(make_cgns_seeds PRIVATE ${CGNS_INCLUDE_DIR})
target_link_libraries(make_cgns_seeds PRIVATE ${CGNS_LIB})
