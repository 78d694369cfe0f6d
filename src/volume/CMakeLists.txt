# Volume processing on HU images: statistics, windowing, thresholds, masks (ARCHITECTURE.md).
add_library(ivorybill_volume hu_statistics.cpp)
target_link_libraries(ivorybill_volume PUBLIC ivorybill_core nlohmann_json::nlohmann_json PRIVATE TBB::tbb)
