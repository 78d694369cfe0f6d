file(GLOB IVORYBILL_SURFACE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# vtk_mesh_test uses VTK types directly, so the test executable links the VTK modules itself.
ivorybill_add_tests(MODULE surface SOURCES ${IVORYBILL_SURFACE_TESTS}
  LIBS ivorybill_surface TBB::tbb fmt::fmt VTK::CommonCore VTK::CommonDataModel)
