# One libFuzzer binary per parser: fuzz_<target>, seeds in fuzz/seeds/<target>.
foreach(t points su2 su2_surface stl plot3d npy yaml dv)
  string(TOUPPER ${t} T)
  add_executable(fuzz_${t} fuzz_parsers.c)
  target_compile_definitions(fuzz_${t} PRIVATE FUZZ_${T})
  target_link_libraries(fuzz_${t} PRIVATE cgrid_static ${MATH_LIB})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
