# The FEM library: the FemModel, TetGen meshing and checks, the exports (CalculiX, Gmsh, FEBio) and the built-in
# neo-Hookean solver (CHOLMOD's supernodal Cholesky through Eigen, Eigen's LDL^T where the tangent is indefinite; Eigen is public since the law's and the element fields'
# headers use its matrices). TetGen is private: only this target includes tetgen.h, so nothing downstream
# recompiles against it. yaml-cpp reads the materials file. Sources are globbed.
file(GLOB IVORYBILL_FEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_fem ${IVORYBILL_FEM_SOURCES})
target_link_libraries(ivorybill_fem PUBLIC ivorybill_core nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE ivorybill_volume tetgen::tetgen suitesparse::cholmod yaml-cpp fmt::fmt)
