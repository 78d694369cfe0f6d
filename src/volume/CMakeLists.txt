# Volume processing on HU images: statistics, windowing, thresholds, masks (ARCHITECTURE.md).
# Sources are globbed: one concept per file.
file(GLOB IVORYBILL_VOLUME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_volume ${IVORYBILL_VOLUME_SOURCES})
target_link_libraries(ivorybill_volume PUBLIC ivorybill_core nlohmann_json::nlohmann_json PRIVATE TBB::tbb)
