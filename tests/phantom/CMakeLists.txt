# Quick tests (tiny preset) and, in their own executable labelled slow, the sample-preset tests.
file(GLOB IVORYBILL_PHANTOM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
file(GLOB IVORYBILL_PHANTOM_SLOW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_slow_test.cpp)
list(REMOVE_ITEM IVORYBILL_PHANTOM_TESTS ${IVORYBILL_PHANTOM_SLOW_TESTS})
ivorybill_add_tests(MODULE phantom SOURCES ${IVORYBILL_PHANTOM_TESTS} LIBS ivorybill_phantom)
ivorybill_add_tests(MODULE phantom NAME phantom_slow SOURCES ${IVORYBILL_PHANTOM_SLOW_TESTS} LIBS ivorybill_phantom SLOW)
