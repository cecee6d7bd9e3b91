# Each numerical test runs twice: on the reference path (CGRID_DEVICE=ref)
# and on the OpenCL device (PoCL in CI). Exit 77 is a skip, never a pass.
set(CGRID_TEST_DEVICE "cpu" CACHE STRING "OpenCL device the *_opencl tests use")
set(CGRID_DATA_DIR "${CMAKE_SOURCE_DIR}/data" CACHE PATH "Reference data folder (data/README.md)")

function(cgrid_test name)
  cmake_parse_arguments(T "BOTH;HOST" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE cgrid_static ${MATH_LIB} ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CGRID_HOST_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${warn})
  target_compile_definitions(${name} PRIVATE CGRID_DATA_DIR="${CGRID_DATA_DIR}"
                                             CGRID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # no table cache: every test solves its tables on its own backend
  # OpenMP threads sleep when idle: suites run side by side (ctest -j)
  set(cache_env "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;CGRID_TABLE_CACHE=0;OMP_WAIT_POLICY=passive")
  # the OpenCL suites solve their (small) tables on the device, not on the
  # host as a CPU device would by default (test_kernel_cache checks that)
  set(device_env "CGRID_HOST_TABLES=0")
  if(T_BOTH)
    add_test(NAME ${name}_ref COMMAND ${name})
    set_tests_properties(${name}_ref PROPERTIES ENVIRONMENT "CGRID_DEVICE=ref;${cache_env}"
                         SKIP_RETURN_CODE 77 LABELS "ref")
    if(NOT CGRID_WITH_OPENCL) # the reference path alone
      return()
    endif()
    add_test(NAME ${name}_opencl COMMAND ${name})
    set_tests_properties(${name}_opencl PROPERTIES
                         ENVIRONMENT "CGRID_DEVICE=${CGRID_TEST_DEVICE};${cache_env};${device_env}"
                         SKIP_RETURN_CODE 77 LABELS "opencl")
  elseif(T_HOST)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${cache_env}" LABELS "ref")
  elseif(CGRID_WITH_OPENCL)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES
                         ENVIRONMENT "CGRID_TEST_OPENCL_DEVICE=${CGRID_TEST_DEVICE};${cache_env};${device_env}"
                         SKIP_RETURN_CODE 77 LABELS "opencl")
  endif()
endfunction()

cgrid_test(test_smooth BOTH)
if(CGRID_WITH_OPENCL) # PoCL's worker threads
cgrid_test(test_runtime HOST)
add_test(NAME test_runtime_user COMMAND test_runtime)
set_tests_properties(test_runtime_user PROPERTIES ENVIRONMENT "POCL_AFFINITY=0" LABELS "ref")
find_program(TASKSET taskset)
cmake_host_system_information(RESULT CGRID_NCPU QUERY NUMBER_OF_LOGICAL_CORES)
if(TASKSET AND CGRID_NCPU GREATER 1) # confined to CPU 1: not pinned
  add_test(NAME test_runtime_confined COMMAND ${TASKSET} -c 1 $<TARGET_FILE:test_runtime>)
  set_tests_properties(test_runtime_confined PROPERTIES LABELS "ref")
endif()
endif()
cgrid_test(test_smooth_parity)
cgrid_test(test_mg_wave HOST)
cgrid_test(test_kernel_cache)
cgrid_test(test_errors BOTH)
cgrid_test(test_model BOTH)
cgrid_test(test_wing BOTH)
cgrid_test(test_model_errors BOTH)
cgrid_test(test_model_parity)
cgrid_test(test_point_order BOTH)
cgrid_test(test_interp_stream BOTH)
cgrid_test(test_locate_scale HOST)
cgrid_test(test_finite_scan HOST)
if(NOT CGRID_SANITIZE)
  add_test(NAME install_check COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh
           ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
  set_tests_properties(install_check PROPERTIES LABELS "install")
endif()
cgrid_test(test_formats HOST LIBS ${CGNS_LIB})
cgrid_test(test_tables HOST LIBS ${CGNS_LIB})
# docs/contributing.md's worked example, compiled and run
cgrid_test(test_format_example HOST)
target_sources(test_format_example PRIVATE ${CMAKE_SOURCE_DIR}/docs/examples/format_obj.c)
target_include_directories(test_formats PRIVATE ${CGNS_INCLUDE_DIR})
cgrid_test(test_case BOTH)
cgrid_test(test_rows BOTH)
cgrid_test(test_deform_into BOTH)
# A CLI script: the cgrid binary, the source and data folders (then ARGS),
# on the reference path with the build's own cache folder.
function(cgrid_cli_test name)
  cmake_parse_arguments(T "" "SCRIPT" "ARGS" ${ARGN})
  if(NOT T_SCRIPT)
    set(T_SCRIPT ${name}.sh)
  endif()
  add_test(NAME ${name} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${T_SCRIPT} $<TARGET_FILE:cgrid_cli>
           ${CMAKE_SOURCE_DIR} ${CGRID_DATA_DIR} ${T_ARGS})
  set_tests_properties(${name} PROPERTIES
                       ENVIRONMENT "CGRID_DEVICE=ref;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache"
                       LABELS "ref")
endfunction()
cgrid_cli_test(cli_test)
cgrid_cli_test(cli_rows_test)
cgrid_cli_test(cli_fit_test)
cgrid_cli_test(cli_tables_test)
cgrid_test(test_outset HOST)
foreach(mode clash diskfull concurrent kill)
  cgrid_cli_test(cli_output_safety_${mode} SCRIPT cli_output_safety_test.sh ARGS ${mode})
  set_tests_properties(cli_output_safety_${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()
set_tests_properties(cli_output_safety_kill PROPERTIES LABELS "ref;slow") # ~2-3 min
cgrid_cli_test(cli_mesh_quality_test)
cgrid_cli_test(cli_small_test)
cgrid_cli_test(cli_errors_test)
add_executable(png_measure png_measure.c) # measures the pictures of cgrid plot
target_link_libraries(png_measure PRIVATE PkgConfig::CAIRO)
target_compile_options(png_measure PRIVATE ${warn})
cgrid_cli_test(cli_plot_test ARGS $<TARGET_FILE:png_measure>)
# compiles every kernel program on an empty cache: slow under the sanitizers
if(CGRID_WITH_OPENCL)
cgrid_cli_test(cli_coldstart_test)
set_tests_properties(cli_coldstart_test PROPERTIES
                     ENVIRONMENT "CGRID_DEVICE=ref;CGRID_TEST_OPENCL_DEVICE=${CGRID_TEST_DEVICE}"
                     SKIP_RETURN_CODE 77 LABELS "opencl;slow")
endif()
cgrid_cli_test(cli_limits_test)
# the gallery demos; fig4 and fig5 build ten 201x81 tables of 64 columns
cgrid_cli_test(cli_gallery_test)
cgrid_cli_test(cli_gallery_slow_test SCRIPT cli_gallery_test.sh ARGS slow)
set_tests_properties(cli_gallery_slow_test PROPERTIES LABELS "ref;slow" TIMEOUT 900)
# refusals take under 1 s (5 s under the sanitizers, beside other suites)
if(CGRID_SANITIZE)
  set(limits_seconds 5)
else()
  set(limits_seconds 1)
endif()
set_tests_properties(cli_limits_test PROPERTIES
                     ENVIRONMENT "CGRID_DEVICE=ref;CGRID_LIMITS_SECONDS=${limits_seconds}"
                     SKIP_RETURN_CODE 77)
cgrid_test(test_limits HOST LIBS ${CGNS_LIB})
target_include_directories(test_limits PRIVATE ${CGNS_INCLUDE_DIR})
add_test(NAME cli_serve_test COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_serve_test.sh
         $<TARGET_FILE:cgrid_cli> ${CMAKE_SOURCE_DIR} ${CGRID_DATA_DIR})
set_tests_properties(cli_serve_test PROPERTIES ENVIRONMENT "CGRID_DEVICE=ref;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache"
                     LABELS "ref" SKIP_RETURN_CODE 77 TIMEOUT 600)
if(CGRID_WITH_OPENCL)
add_test(NAME cli_serve_test_opencl COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_serve_test.sh
         $<TARGET_FILE:cgrid_cli> ${CMAKE_SOURCE_DIR} ${CGRID_DATA_DIR})
set_tests_properties(cli_serve_test_opencl PROPERTIES
                     ENVIRONMENT "CGRID_DEVICE=${CGRID_TEST_DEVICE};XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache"
                     LABELS "opencl" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
add_test(NAME cli_serve_page_test COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_serve_test.sh --page
         $<TARGET_FILE:cgrid_cli> ${CMAKE_SOURCE_DIR} ${CGRID_DATA_DIR})
set_tests_properties(cli_serve_page_test PROPERTIES ENVIRONMENT "CGRID_DEVICE=ref;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache"
                     LABELS "ref" SKIP_RETURN_CODE 77 TIMEOUT 300)
cgrid_test(test_ffd BOTH)
cgrid_test(test_solvers BOTH)
cgrid_test(test_table_cache BOTH)
target_compile_definitions(test_table_cache PRIVATE CGRID_CLI="$<TARGET_FILE:cgrid_cli>")
cgrid_test(test_jacobian BOTH)
cgrid_test(test_fit BOTH)
cgrid_test(test_annulus BOTH)
cgrid_test(test_diagnose BOTH)
cgrid_test(test_algebraic BOTH)
cgrid_test(test_face_smoothing BOTH)
cgrid_test(test_interior BOTH)
cgrid_test(test_table_f32 BOTH)
cgrid_test(test_table_free BOTH)
cgrid_test(test_mesh_quality BOTH LIBS ${CGNS_LIB})
target_include_directories(test_mesh_quality PRIVATE ${CGNS_INCLUDE_DIR})
cgrid_test(test_pointset BOTH)

# MPI (docs/mpi.md): the distributed model against the serial one under 1-4
# ranks, and the CLI over mpirun; without MPI each is reported as skipped.
if(CGRID_HAVE_MPI)
  set(mpi_env "CGRID_DEVICE=ref;CGRID_TABLE_CACHE=0;OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")
  if(CGRID_SANITIZE) # Open MPI's plugins leave allocations LeakSanitizer cannot name
    list(APPEND mpi_env "ASAN_OPTIONS=detect_leaks=0")
  endif()
  add_executable(test_mpi test_mpi.c) # runs only under mpirun
  target_link_libraries(test_mpi PRIVATE cgrid_static ${MATH_LIB})
  target_include_directories(test_mpi PRIVATE ${CMAKE_SOURCE_DIR}/host ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(test_mpi PRIVATE ${warn})
  target_compile_definitions(test_mpi PRIVATE CGRID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  foreach(n 1 2 3 4)
    add_test(NAME test_mpi_${n} COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe --allow-run-as-root
             -n ${n} $<TARGET_FILE:test_mpi>)
    set_tests_properties(test_mpi_${n} PROPERTIES LABELS "mpi" TIMEOUT 180 SKIP_RETURN_CODE 77
      ENVIRONMENT "${mpi_env}")
    add_test(NAME test_mpi_cols_${n} COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe
             --allow-run-as-root -n ${n} $<TARGET_FILE:test_mpi>) # keep-columns mode
    set_tests_properties(test_mpi_cols_${n} PROPERTIES LABELS "mpi" TIMEOUT 180
      SKIP_RETURN_CODE 77 ENVIRONMENT "${mpi_env};CGRID_MPI_TABLE_REPLICATE_BYTES=0")
  endforeach()
  add_test(NAME cli_mpi_test COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_mpi_test.sh
           $<TARGET_FILE:cgrid_cli> ${CMAKE_SOURCE_DIR} ${CGRID_DATA_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(cli_mpi_test PROPERTIES LABELS "mpi" TIMEOUT 300 SKIP_RETURN_CODE 77
    ENVIRONMENT "${mpi_env}")
else()
  foreach(t test_mpi cli_mpi_test)
    add_test(NAME ${t} COMMAND sh -c "echo 'SKIP: built without MPI (CGRID_WITH_MPI)'; exit 77")
    set_tests_properties(${t} PROPERTIES LABELS "mpi" TIMEOUT 10 SKIP_RETURN_CODE 77)
  endforeach()
endif()

# The shared library exports exactly the functions of the public headers.
set(public_headers ${CMAKE_SOURCE_DIR}/include/cgrid.h)
if(CGRID_HAVE_MPI)
  list(APPEND public_headers ${CMAKE_SOURCE_DIR}/include/cgrid_mpi.h)
endif()
add_test(NAME exports_test COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/exports_test.sh
         $<TARGET_FILE:cgrid> ${public_headers})
set_tests_properties(exports_test PROPERTIES LABELS "ref")
# `make demo` prints no "Entering/Leaving directory" lines (stand-in tools).
add_test(NAME make_quiet_test COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_quiet_test.sh
         ${CMAKE_SOURCE_DIR})
set_tests_properties(make_quiet_test PROPERTIES LABELS "ref")
# Which backend a device string picks, with and without the OpenCL backend.
if(CGRID_WITH_OPENCL)
  cgrid_cli_test(cli_backend_test ARGS opencl)
else()
  cgrid_cli_test(cli_backend_test ARGS none)
endif()
