cmake_minimum_required(VERSION 3.25)
project(turnstyle VERSION 0.1.0 LANGUAGES C CXX)

set(TURNSTYLE_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(TURNSTYLE_BUILD_TESTS "Build the doctest suites" ${TURNSTYLE_TOP_LEVEL})
option(TURNSTYLE_BUILD_TOOLS "Build the turnstyle CLI and benchmarks" ${TURNSTYLE_TOP_LEVEL})
option(TURNSTYLE_BUILD_BENCH "Build the benchmarks (tools/bench) with the tools" ON)
option(TURNSTYLE_BUILD_IO "Build turnstyle::io (tinygltf, Draco)" ON)
option(TURNSTYLE_BUILD_BRIDGE "Build turnstyle::bridge (libusb)" ON)
option(TURNSTYLE_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(TURNSTYLE_WARNINGS_AS_ERRORS "Treat warnings as errors" OFF)
option(TURNSTYLE_NATIVE "Optimize for this machine (-march=native); off for portable builds" OFF)
set(TURNSTYLE_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")
set(TURNSTYLE_BUILD_PYTHON AUTO CACHE STRING "Build the Python module (adapters/python): ON, OFF, or AUTO (when pybind11 and Python are found, natively, without sanitizers)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Project-wide flags for our own targets only (third-party code is compiled without them).
add_library(turnstyle_flags INTERFACE)
target_compile_options(turnstyle_flags INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${TURNSTYLE_WARNINGS_AS_ERRORS}>:-Werror>
  $<$<BOOL:${TURNSTYLE_NATIVE}>:-march=native>
  # g++ 12 reports false -Wrestrict positives inside std::string concatenation (GCC PR 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)
# libFuzzer's coverage instrumentation for the code the fuzz targets reach: the parsers and the
# bridge (turnstyle_io, turnstyle_bridge, the targets) and the core units they call (CRCs, byte
# readers, Mesh, Status, validation; lib/CMakeLists.txt). Not the numeric core: the same tree runs the unit suites
# under the sanitizers, and edge counters plus comparison tracing in Eigen loops would slow
# them about threefold for edges no parser reaches. The fuzz targets add -fsanitize=fuzzer.
add_library(turnstyle_fuzz_coverage INTERFACE)
if(TURNSTYLE_BUILD_FUZZERS)
  target_compile_options(turnstyle_fuzz_coverage INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(TURNSTYLE_SANITIZE)
  target_compile_options(turnstyle_flags INTERFACE -fsanitize=${TURNSTYLE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(turnstyle_flags INTERFACE -fsanitize=${TURNSTYLE_SANITIZE})
  # Instrumented code is larger, so clang's inliner leaves Eigen's small fixed-size kernels
  # (its EIGEN_STRONG_INLINE functions) as calls: in the sanitizer trees they are forced
  # inline, as an optimized build inlines them. The instrumentation is the same; the suites
  # run faster (docs/benchmarks.md, "Sanitizer trees").
  target_compile_definitions(turnstyle_flags INTERFACE "EIGEN_STRONG_INLINE=inline __attribute__((always_inline))")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# Header-only host packages (Spectra, doctest) sit in /usr/include; handing all of that folder to
# a cross compiler would shadow the target's C library, so only their own folders are linked in.
set(TURNSTYLE_HOST_HEADERS "")
if(CMAKE_CROSSCOMPILING)
  set(TURNSTYLE_HOST_HEADERS ${CMAKE_BINARY_DIR}/host-headers)
  file(MAKE_DIRECTORY ${TURNSTYLE_HOST_HEADERS})
  foreach(dir Spectra doctest)
    if(NOT EXISTS ${TURNSTYLE_HOST_HEADERS}/${dir})
      file(CREATE_LINK /usr/include/${dir} ${TURNSTYLE_HOST_HEADERS}/${dir} SYMBOLIC)
    endif()
  endforeach()
endif()

# Every find_package(Python3) of the project — the test scripts' interpreter (the pose
# generator of tests/realdata needs NumPy) and the Python module's below — prefers the system
# interpreter, where tools/bootstrap.sh installs Debian's python3-numpy, -pytest and -dask, over
# one first on PATH (a pyenv python3 on these VMs). Set before the first lookup: find_package
# caches what it finds first, so a later preference only held from the second configure on.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()

include(cmake/TurnstyleTesting.cmake)
add_subdirectory(lib)
if(TURNSTYLE_BUILD_IO)
  add_subdirectory(adapters)
endif()
if(TURNSTYLE_BUILD_BRIDGE AND TURNSTYLE_BUILD_IO)
  add_subdirectory(firmware_bridge)
endif()
if(TURNSTYLE_BUILD_TOOLS AND TURNSTYLE_BUILD_IO)
  add_subdirectory(tools)
endif()
if(TURNSTYLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The Python module. The system interpreter is preferred (Debian's python3-numpy, -pytest and
# -dask are installed for it; a pyenv or venv python3 earlier on PATH would not see them).
if(TURNSTYLE_BUILD_IO AND NOT TURNSTYLE_BUILD_PYTHON STREQUAL "OFF")
  set(python_wanted FALSE)
  if(TURNSTYLE_BUILD_PYTHON STREQUAL "AUTO")
    if(NOT CMAKE_CROSSCOMPILING AND NOT TURNSTYLE_SANITIZE)
      set(python_wanted TRUE)
    endif()
  elseif(TURNSTYLE_BUILD_PYTHON)
    set(python_wanted TRUE)
  endif()
  if(python_wanted)
    find_package(Python3 COMPONENTS Interpreter Development.Module)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(Python3_FOUND AND pybind11_FOUND)
      add_subdirectory(adapters/python)
    elseif(TURNSTYLE_BUILD_PYTHON STREQUAL "AUTO")
      message(STATUS "turnstyle: the Python module is not built (pybind11-dev or python3-dev missing; tools/bootstrap.sh installs them)")
    else()
      message(FATAL_ERROR "TURNSTYLE_BUILD_PYTHON=ON needs pybind11 (pybind11-dev) and Python 3 development files")
    endif()
  endif()
endif()

# Package config so that a host project can find_package(turnstyle CONFIG).
install(EXPORT turnstyleTargets NAMESPACE turnstyle:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/turnstyle)
configure_package_config_file(cmake/turnstyleConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/turnstyleConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/turnstyle)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/turnstyleConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/turnstyleConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/turnstyleConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/turnstyle)
