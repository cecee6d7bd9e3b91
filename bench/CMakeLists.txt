# Benchmarks print JSON lines; run them by hand or with `make bench`.
foreach(b bench_smooth bench_deform bench_ffd bench_solvers bench_interp bench_vjp bench_coldstart
          bench_locate)
  add_executable(${b} ${b}.c)
  target_link_libraries(${b} PRIVATE cgrid_static ${MATH_LIB})
  target_include_directories(${b} PRIVATE ${CMAKE_SOURCE_DIR}/host)
  target_compile_options(${b} PRIVATE ${warn})
endforeach()
# runs the cgrid binary itself
target_compile_definitions(bench_coldstart PRIVATE CGRID_CLI="$<TARGET_FILE:cgrid_cli>")
