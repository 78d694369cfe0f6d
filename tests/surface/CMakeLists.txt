file(GLOB IVORYBILL_SURFACE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# vtk_mesh_test uses VTK types directly, so the test executable links the VTK modules itself.
ivorybill_add_tests(MODULE surface SOURCES ${IVORYBILL_SURFACE_TESTS}
  LIBS ivorybill_surface TBB::tbb fmt::fmt VTK::CommonCore VTK::CommonDataModel)
# Slow tests (phantom-size inputs) live in slow/ and form their own executable labelled "slow".
file(GLOB IVORYBILL_SURFACE_SLOW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slow/*_test.cpp)
ivorybill_add_tests(MODULE surface NAME surface_slow SLOW SOURCES ${IVORYBILL_SURFACE_SLOW_TESTS}
  LIBS ivorybill_surface ivorybill_volume ivorybill_phantom ivorybill_io TBB::tbb fmt::fmt)
