# Benchmarks print JSON lines; run them by hand or with `make bench`.
foreach(b bench_smooth bench_deform bench_ffd bench_solvers bench_interp bench_vjp bench_coldstart
          bench_locate bench_rows)
  add_executable(${b} ${b}.c)
  target_link_libraries(${b} PRIVATE cgrid_static ${MATH_LIB})
  target_include_directories(${b} PRIVATE ${CGRID_HOST_INCLUDE_DIRS})
  target_compile_options(${b} PRIVATE ${warn})
endforeach()
# runs the cgrid binary itself
target_compile_definitions(bench_coldstart PRIVATE CGRID_CLI="$<TARGET_FILE:cgrid_cli>")
# cgrid serve under load against the same work in process (not part of make bench's list:
# it starts the service and uses the loopback network).
add_executable(bench_serve bench_serve.c)
find_package(Threads REQUIRED)
target_link_libraries(bench_serve PRIVATE cgrid_static Threads::Threads ${MATH_LIB})
target_include_directories(bench_serve PRIVATE ${CGRID_HOST_INCLUDE_DIRS})
target_compile_options(bench_serve PRIVATE ${warn})
target_compile_definitions(bench_serve PRIVATE CGRID_CLI="$<TARGET_FILE:cgrid_cli>"
                                               CGRID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# the model over MPI ranks: run under mpirun (docs/mpi.md)
if(CGRID_HAVE_MPI)
  add_executable(bench_mpi bench_mpi.c)
  target_link_libraries(bench_mpi PRIVATE cgrid_static ${MATH_LIB})
  target_include_directories(bench_mpi PRIVATE ${CMAKE_SOURCE_DIR}/host)
  target_compile_options(bench_mpi PRIVATE ${warn})
endif()
