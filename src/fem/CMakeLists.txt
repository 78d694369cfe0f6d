# FEM meshing: TetGen's check of animation meshes (-d, self-intersections; optionally a tetrahedralization).
# TetGen is private: only this target includes tetgen.h, so nothing downstream recompiles against it.
# Sources are globbed.
file(GLOB IVORYBILL_FEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_fem ${IVORYBILL_FEM_SOURCES})
target_link_libraries(ivorybill_fem PUBLIC ivorybill_core nlohmann_json::nlohmann_json
  PRIVATE tetgen::tetgen fmt::fmt)
