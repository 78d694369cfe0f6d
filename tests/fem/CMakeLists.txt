file(GLOB IVORYBILL_FEM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER IVORYBILL_FEM_TESTS EXCLUDE REGEX "_slow_test\\.cpp$")
# The fixtures of tests/surface (icospheres, cubes) are reused; the surface library repairs meshes first.
ivorybill_add_tests(MODULE fem SOURCES ${IVORYBILL_FEM_TESTS}
  LIBS ivorybill_fem ivorybill_surface ivorybill_io ivorybill_phantom fmt::fmt)
target_include_directories(ivorybill_fem_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../surface)
ivorybill_add_tests(MODULE fem NAME fem_slow SLOW SOURCES animation_mesh_slow_test.cpp static_solver_slow_test.cpp
  patagium_fem_slow_test.cpp LIBS ivorybill_fem ivorybill_surface ivorybill_phantom)
