cmake_minimum_required(VERSION 3.20)
project(cgrid VERSION 0.2.0 LANGUAGES C)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(CGRID_WERROR "Treat warnings as errors (make check and CI turn it on)" OFF)
option(CGRID_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CGRID_BUILD_TESTS "Build the ctest suites" ON)
option(CGRID_BUILD_BENCH "Build the benchmarks" ON)
option(CGRID_FUZZ "Build libFuzzer targets for the parsers (clang)" OFF)
option(CGRID_WITH_OPENCL "Build the OpenCL backend (OFF: the reference path alone)" ON)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

set(CGRID_DEVICE_LIBS "")
if(CGRID_WITH_OPENCL)
  find_package(OpenCL REQUIRED)
  set(CGRID_DEVICE_LIBS OpenCL::OpenCL)
endif()
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_library(MATH_LIB m)
find_path(CGNS_INCLUDE_DIR cgnslib.h REQUIRED)
find_library(CGNS_LIB cgns REQUIRED)
find_path(YAML_INCLUDE_DIR yaml.h REQUIRED)
find_library(YAML_LIB yaml REQUIRED)
find_path(INIH_INCLUDE_DIR ini.h REQUIRED)
find_library(INIH_LIB inih REQUIRED)
find_path(LAPACKE_INCLUDE_DIR lapacke.h REQUIRED)
find_library(LAPACKE_LIB lapacke REQUIRED)
find_path(NLOPT_INCLUDE_DIR nlopt.h REQUIRED)
find_library(NLOPT_LIB nlopt REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIB xxhash REQUIRED)
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)  # cgrid serve
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
# MPI (docs/mpi.md): AUTO builds it in when found, ON requires it, OFF leaves it out
set(CGRID_WITH_MPI AUTO CACHE STRING "Open MPI support: AUTO, ON or OFF")
set_property(CACHE CGRID_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
set(CGRID_HAVE_MPI OFF)
if(NOT CGRID_WITH_MPI STREQUAL "OFF")
  if(CGRID_WITH_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS C)
  else()
    find_package(MPI COMPONENTS C)
  endif()
  if(MPI_C_FOUND)
    set(CGRID_HAVE_MPI ON)
  endif()
endif()
message(STATUS "cgrid: MPI ${CGRID_HAVE_MPI}")

set(warn -Wall -Wextra -Wshadow -Wstrict-prototypes -Wno-unused-parameter)
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  list(APPEND warn -Wno-format-truncation) # messages are cut on purpose
endif()
if(CGRID_WERROR)
  list(APPEND warn -Werror)
endif()
add_compile_definitions(_POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
if(CGRID_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(CGRID_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Library sources by folder (layers: docs/internals.md), and any still
# directly in host/. The OpenCL backend's own files are in
# host/device/opencl; without it a stub there says why.
set(CGRID_HOST_DIRS core device solve model io case mpi)
set(CGRID_HOST_INCLUDE_DIRS ${CMAKE_SOURCE_DIR}/host)
foreach(d ${CGRID_HOST_DIRS} device/opencl)
  list(APPEND CGRID_HOST_INCLUDE_DIRS ${CMAKE_SOURCE_DIR}/host/${d})
endforeach()
file(GLOB CGRID_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/*.c)
foreach(d ${CGRID_HOST_DIRS})
  file(GLOB d_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/${d}/*.c)
  list(APPEND CGRID_LIB_SOURCES ${d_sources})
endforeach()
file(GLOB CGRID_CL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/device/opencl/*.c)
set(CGRID_CL_NONE ${CMAKE_SOURCE_DIR}/host/device/opencl/backend_cl_none.c)
list(REMOVE_ITEM CGRID_CL_SOURCES ${CGRID_CL_NONE})
if(CGRID_WITH_OPENCL)
  # Kernels: real .cl files, embedded into the library at build time.
  file(GLOB CGRID_KERNELS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/kernels/*.cl)
  set(EMBED_C ${CMAKE_BINARY_DIR}/kernels_embedded.c)
  string(REPLACE ";" "|" CGRID_KERNELS_ARG "${CGRID_KERNELS}")
  add_custom_command(OUTPUT ${EMBED_C}
    COMMAND ${CMAKE_COMMAND} "-DSOURCES=${CGRID_KERNELS_ARG}" -DOUT=${EMBED_C}
            -P ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
    DEPENDS ${CGRID_KERNELS} ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
    COMMENT "Embedding OpenCL kernels" VERBATIM)
  list(APPEND CGRID_LIB_SOURCES ${CGRID_CL_SOURCES} ${EMBED_C})
else()
  list(APPEND CGRID_LIB_SOURCES ${CGRID_CL_NONE})
endif()

add_library(cgrid_obj OBJECT ${CGRID_LIB_SOURCES})
target_include_directories(cgrid_obj PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> "$<BUILD_INTERFACE:${CGRID_HOST_INCLUDE_DIRS}>")
target_compile_options(cgrid_obj PRIVATE ${warn})
target_link_libraries(cgrid_obj PUBLIC ${CGRID_DEVICE_LIBS} OpenMP::OpenMP_C)
target_include_directories(cgrid_obj PRIVATE ${CGNS_INCLUDE_DIR} ${YAML_INCLUDE_DIR} ${INIH_INCLUDE_DIR}
  ${LAPACKE_INCLUDE_DIR} ${NLOPT_INCLUDE_DIR} ${XXHASH_INCLUDE_DIR})
# Only what include/cgrid.h marks CGRID_EXPORT leaves the shared library.
set_target_properties(cgrid_obj PROPERTIES C_VISIBILITY_PRESET hidden)
if(CGRID_HAVE_MPI)
  target_link_libraries(cgrid_obj PUBLIC MPI::MPI_C)
  target_compile_definitions(cgrid_obj PUBLIC CGRID_HAVE_MPI=1)
endif()

add_library(cgrid SHARED $<TARGET_OBJECTS:cgrid_obj>)
add_library(cgrid_static STATIC $<TARGET_OBJECTS:cgrid_obj>)
set_target_properties(cgrid_static PROPERTIES OUTPUT_NAME cgrid)
set_target_properties(cgrid PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
foreach(t cgrid cgrid_static)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${t} PUBLIC ${CGRID_DEVICE_LIBS} OpenMP::OpenMP_C ${MATH_LIB})
  if(CGRID_HAVE_MPI)
    target_link_libraries(${t} PUBLIC MPI::MPI_C)
    target_compile_definitions(${t} PUBLIC CGRID_HAVE_MPI=1)
  endif()
  target_link_libraries(${t} PRIVATE ${CGNS_LIB} ${YAML_LIB} ${INIH_LIB} ${LAPACKE_LIB} ${NLOPT_LIB}
                        ${XXHASH_LIB})
endforeach()

# Command-line tool (front end: public API only, plus cairo for pictures and
# libmicrohttpd + jansson for `cgrid serve`, whose OpenAPI document and page
# are embedded like the kernels).
set(SERVE_ASSETS ${CMAKE_SOURCE_DIR}/docs/openapi.json ${CMAKE_SOURCE_DIR}/host/serve/page.html)
set(SERVE_ASSETS_C ${CMAKE_BINARY_DIR}/serve_assets.c)
string(REPLACE ";" "|" SERVE_ASSETS_ARG "${SERVE_ASSETS}")
add_custom_command(OUTPUT ${SERVE_ASSETS_C}
  COMMAND ${CMAKE_COMMAND} "-DSOURCES=${SERVE_ASSETS_ARG}" "-DNAMES=serve_openapi_json|serve_page_html"
          -DOUT=${SERVE_ASSETS_C} -P ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${SERVE_ASSETS} ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the OpenAPI document and the page of cgrid serve" VERBATIM)
# The gallery demos' airfoils (data/), embedded the same way.
set(DEMO_DATA ${CMAKE_SOURCE_DIR}/data/naca0012.dat ${CMAKE_SOURCE_DIR}/data/rae2822.dat)
set(DEMO_DATA_C ${CMAKE_BINARY_DIR}/demo_data.c)
string(REPLACE ";" "|" DEMO_DATA_ARG "${DEMO_DATA}")
add_custom_command(OUTPUT ${DEMO_DATA_C}
  COMMAND ${CMAKE_COMMAND} "-DSOURCES=${DEMO_DATA_ARG}" "-DNAMES=gal_naca0012_dat|gal_rae2822_dat"
          -DOUT=${DEMO_DATA_C} -P ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${DEMO_DATA} ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the airfoils of the gallery demos" VERBATIM)
file(GLOB CGRID_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/cli/*.c
     ${CMAKE_SOURCE_DIR}/host/serve/*.c)
add_executable(cgrid_cli ${CGRID_CLI_SOURCES} ${SERVE_ASSETS_C} ${DEMO_DATA_C})
set_target_properties(cgrid_cli PROPERTIES OUTPUT_NAME cgrid)
target_compile_options(cgrid_cli PRIVATE ${warn})
# cgrid demo rotor37 reads data/ (or $CGRID_DATA_DIR)
target_compile_definitions(cgrid_cli PRIVATE CGRID_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
find_package(Threads REQUIRED)
target_link_libraries(cgrid_cli PRIVATE cgrid_static PkgConfig::CAIRO PkgConfig::MHD
                      PkgConfig::JANSSON Threads::Threads ${MATH_LIB})

install(TARGETS cgrid cgrid_static cgrid_cli EXPORT cgridTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/cgrid.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(CGRID_HAVE_MPI)
  install(FILES include/cgrid_mpi.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()
install(EXPORT cgridTargets NAMESPACE cgrid:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cgrid)
configure_package_config_file(cmake/cgridConfig.cmake.in ${CMAKE_BINARY_DIR}/cgridConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cgrid)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cgridConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cgridConfig.cmake ${CMAKE_BINARY_DIR}/cgridConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cgrid)
file(RELATIVE_PATH CGRID_PC_TO_PREFIX "${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
if(CGRID_WITH_OPENCL)
  set(CGRID_PC_OPENCL "OpenCL ")
endif()
configure_file(cmake/cgrid.pc.in ${CMAKE_BINARY_DIR}/cgrid.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/cgrid.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(CGRID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CGRID_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CGRID_FUZZ)
  add_subdirectory(fuzz)
endif()
