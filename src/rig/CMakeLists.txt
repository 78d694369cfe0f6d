# Rig: bone separation and naming, the vertebral column's parts, joint-centre fits (Ceres: sphere, ellipsoid,
# hinge; functional SCoRE/SARA across scanned poses), rigid registration and tracking of bones between scans,
# joints placed by rules, and the rig model (hierarchy, frames, limits).
# Ceres and TBB are private: the API takes and returns core value types only (glm, std::vector, TriMesh);
# only the sources include fit_support.h, the one header that includes Ceres.
# ivorybill_surface is private too: registration and pose tracking find closest points with its
# MeshDistanceField and build bone surfaces with voxel_set_surface; ivorybill_volume (private) gives bone
# separation and the cavities their components and distances.
file(GLOB IVORYBILL_RIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_rig ${IVORYBILL_RIG_SOURCES})
target_link_libraries(ivorybill_rig PUBLIC ivorybill_core nlohmann_json::nlohmann_json glm::glm
  PRIVATE ivorybill_surface ivorybill_volume Ceres::ceres TBB::tbb fmt::fmt)
