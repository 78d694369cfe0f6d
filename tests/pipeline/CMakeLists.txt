file(GLOB IVORYBILL_PIPELINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER IVORYBILL_PIPELINE_TESTS EXCLUDE REGEX "_slow_test\\.cpp$")
ivorybill_add_tests(MODULE pipeline SOURCES ${IVORYBILL_PIPELINE_TESTS} LIBS ivorybill_pipeline)
file(GLOB IVORYBILL_PIPELINE_SLOW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_slow_test.cpp)
if(IVORYBILL_PIPELINE_SLOW_TESTS)
  # The slow tests include the Slurm executor's on the one local cluster (scripts/slurm_local.sh).
  ivorybill_add_tests(MODULE pipeline NAME pipeline_slow SLOW RESOURCE_LOCK slurm SOURCES ${IVORYBILL_PIPELINE_SLOW_TESTS} LIBS ivorybill_pipeline)
endif()
