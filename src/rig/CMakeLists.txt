# Rig: joint-centre fits (Ceres: sphere, ellipsoid, hinge; functional SCoRE/SARA across scanned poses),
# rigid registration of bones between scans, and (later) the skeleton model, bone separation and frames.
# Ceres and TBB are private: the API takes and returns core value types only (glm, std::vector, TriMesh).
# ivorybill_surface is private too: rigid registration finds closest points with its MeshDistanceField;
# ivorybill_volume (private) gives bone separation and the cavities their components and distances.
file(GLOB IVORYBILL_RIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_rig ${IVORYBILL_RIG_SOURCES})
target_link_libraries(ivorybill_rig PUBLIC ivorybill_core nlohmann_json::nlohmann_json glm::glm
  PRIVATE ivorybill_surface ivorybill_volume Ceres::ceres TBB::tbb fmt::fmt)
