cmake_minimum_required(VERSION 3.20)
project(ivorybill VERSION 0.1.0 LANGUAGES C CXX)

# One target per src/ folder (libraries; src/cli the command); dependencies point downward only:
# cli -> pipeline -> {qa, fem, rig, surface, phantom, volume, io} -> core (README, "Layout").
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(IVORYBILL_BUILD_TESTS "Build the test suite" ON)
option(IVORYBILL_BUILD_BENCHMARKS "Build tests/bench" ON)
# The libFuzzer targets of tests/fuzz (scripts/fuzz.sh, build-fuzz/): clang only; every ivorybill source is
# compiled with the fuzzer's coverage instrumentation, ASan and UBSan. Tests, benchmarks, notebooks and the
# command are left out of such a build.
option(IVORYBILL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
# ASan + UBSan for the whole build (scripts/sanitize.sh, build-asan/): any report stops the program, so a
# test with one fails. Debian's VTK, OpenVDB and TBB are not instrumented (docs/building.md, "Sanitizers").
option(IVORYBILL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(IVORYBILL_FUZZ AND IVORYBILL_SANITIZE)
  message(FATAL_ERROR "IVORYBILL_FUZZ already sanitizes; use a build folder for each")
endif()
if(IVORYBILL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "IVORYBILL_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  set(IVORYBILL_BUILD_TESTS OFF)
  set(IVORYBILL_BUILD_BENCHMARKS OFF)
  # -Wno-unknown-warning-option: the gcc-only warning flags some targets pass.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -Wno-unknown-warning-option)
  add_link_options(-fsanitize=address,undefined)
endif()
if(IVORYBILL_SANITIZE OR IVORYBILL_FUZZ)
  # Under AddressSanitizer Eigen aligns its own heap blocks (its test of __SANITIZE_ADDRESS__), while Debian's
  # Ceres, built without, frees them with plain free(): a matrix resized in ivorybill's code and freed in Ceres's
  # is then an alloc-dealloc mismatch (ceres::Covariance, rig/hinge_fit.cpp). glibc's malloc is 16-byte
  # aligned on x86-64, as Eigen needs, so both sides agree on plain malloc.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(IVORYBILL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(IvorybillDependencies)
# A dependency's find module sets BUILD_SHARED_LIBS; ivorybill's own libraries stay static.
set(BUILD_SHARED_LIBS OFF)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

set(IVORYBILL_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${IVORYBILL_BIN_DIR})

add_subdirectory(src/core)
add_subdirectory(src/io)
add_subdirectory(src/phantom)
add_subdirectory(src/volume)
add_subdirectory(src/surface)
add_subdirectory(src/rig)
add_subdirectory(src/motion)
add_subdirectory(src/fem)
add_subdirectory(src/qa)
add_subdirectory(src/pipeline)
if(IVORYBILL_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(src/cli)

if(IVORYBILL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(notebooks_cpp)
if(IVORYBILL_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
