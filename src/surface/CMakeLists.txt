# Surfaces from volumes: isosurfaces (VTK flying edges, OpenVDB), smoothing, decimation, mesh metrics.
# OpenVDB and meshoptimizer are private: only isosurface_openvdb.cpp and decimation.cpp include them, so
# nothing downstream recompiles or links against their headers. Likewise Ceres (symmetry fit) and CGAL
# (mesh repair: the one slow translation unit, mesh_repair.cpp).
file(GLOB IVORYBILL_SURFACE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_surface ${IVORYBILL_SURFACE_SOURCES})
target_link_libraries(ivorybill_surface PUBLIC ivorybill_core nlohmann_json::nlohmann_json
  PRIVATE ivorybill_volume TBB::tbb fmt::fmt VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore
  VTK::FiltersGeneral OpenVDB::openvdb meshoptimizer::meshoptimizer Ceres::ceres CGAL::CGAL)
