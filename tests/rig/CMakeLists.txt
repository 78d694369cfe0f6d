file(GLOB IVORYBILL_RIG_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
ivorybill_add_tests(MODULE rig SOURCES ${IVORYBILL_RIG_TESTS} LIBS ivorybill_rig ivorybill_phantom TBB::tbb fmt::fmt)
# Slow tests (phantom-size inputs) live in slow/ and form their own executable labelled "slow".
file(GLOB IVORYBILL_RIG_SLOW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slow/*_test.cpp)
ivorybill_add_tests(MODULE rig NAME rig_slow SLOW SOURCES ${IVORYBILL_RIG_SLOW_TESTS}
  LIBS ivorybill_rig ivorybill_phantom ivorybill_volume TBB::tbb fmt::fmt)
