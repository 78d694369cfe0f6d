# Surfaces from volumes: isosurfaces (VTK flying edges, OpenVDB), slice contours and contour tiling,
# smoothing, decimation, repair, mesh-to-mesh distance, the symmetry plane and mirroring, mesh metrics.
# OpenVDB and meshoptimizer are private: only isosurface_openvdb.cpp and decimation.cpp include them, so
# nothing downstream recompiles against their headers. Likewise VTK (the vtk_* wrappers, isosurface.cpp,
# smoothing.cpp), Ceres (symmetry_plane.cpp) and CGAL (mesh_repair.cpp, the one slow translation unit, and
# the 2D triangulation of contour_caps.cpp).
file(GLOB IVORYBILL_SURFACE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_surface ${IVORYBILL_SURFACE_SOURCES})
target_link_libraries(ivorybill_surface PUBLIC ivorybill_core nlohmann_json::nlohmann_json
  PRIVATE ivorybill_volume TBB::tbb fmt::fmt VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore
  VTK::FiltersGeneral OpenVDB::openvdb meshoptimizer::meshoptimizer Ceres::ceres CGAL::CGAL)
