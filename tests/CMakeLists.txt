# GoogleTest executables per module (tests/<module>/*_test.cpp; a module's slow tests in an executable of
# their own), each test labelled with its module and with "quick" or "slow", so `ctest -L quick` is the
# fast subset. Test executables depend on the libraries (and some on the `ivorybill` command), never the
# other way, so `ninja ivorybill` builds no test.
include(GoogleTest)

# ivorybill_add_tests(MODULE name SOURCES a_test.cpp ... LIBS targets... [SLOW] [RESOURCE_LOCK name])
# RESOURCE_LOCK: tests of executables naming the same lock never run at once (a local Slurm cluster).
function(ivorybill_add_tests)
  cmake_parse_arguments(T "SLOW" "MODULE;NAME;RESOURCE_LOCK" "SOURCES;LIBS" ${ARGN})
  if(NOT T_NAME)
    set(T_NAME ${T_MODULE})
  endif()
  set(exe ivorybill_${T_NAME}_tests)
  if(NOT T_SOURCES)
    message(WARNING "tests/${T_MODULE}: no *_test.cpp yet; ${exe} not built")
    return()
  endif()
  add_executable(${exe} ${T_SOURCES})
  target_link_libraries(${exe} PRIVATE ${T_LIBS} ivorybill_test_support GTest::gtest GTest::gmock GTest::gtest_main)
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(T_SLOW)
    set(speed slow)
  else()
    set(speed quick)
  endif()
  gtest_discover_tests(${exe}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    TEST_LIST ${exe}_TESTS
    DISCOVERY_TIMEOUT 60)
  # gtest_discover_tests flattens list-valued properties, so the two labels are set by a script that
  # ctest includes after the discovered tests.
  # A sanitized build (IVORYBILL_SANITIZE, scripts/sanitize.sh) labels its tests "sanitize" as well.
  set(labels "${T_MODULE};${speed}")
  if(IVORYBILL_SANITIZE)
    set(labels "${labels};sanitize")
  endif()
  set(labels_script ${CMAKE_CURRENT_BINARY_DIR}/${exe}_labels.cmake)
  file(WRITE ${labels_script}
    "if(${exe}_TESTS)\n  set_tests_properties(\${${exe}_TESTS} PROPERTIES LABELS \"${labels}\")\nendif()\n")
  if(T_RESOURCE_LOCK)
    file(APPEND ${labels_script}
      "if(${exe}_TESTS)\n  set_tests_properties(\${${exe}_TESTS} PROPERTIES RESOURCE_LOCK ${T_RESOURCE_LOCK})\nendif()\n")
  endif()
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_script})
endfunction()

add_library(ivorybill_test_support STATIC support/test_support.cpp)
target_include_directories(ivorybill_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ivorybill_test_support PUBLIC ivorybill_core GTest::gtest)
if(IVORYBILL_SANITIZE)
  target_compile_definitions(ivorybill_test_support PRIVATE IVORYBILL_SANITIZED_BUILD)  # time_limit()
endif()
target_compile_definitions(ivorybill_test_support PRIVATE
  IVORYBILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IVORYBILL_BIN="${IVORYBILL_BIN_DIR}/ivorybill")

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(phantom)
add_subdirectory(volume)
add_subdirectory(surface)
add_subdirectory(rig)
add_subdirectory(motion)
add_subdirectory(fem)
add_subdirectory(qa)
add_subdirectory(pipeline)
add_subdirectory(cli)
