# Volume processing on HU images: statistics, windowing, thresholds, masks, components, distances, morphology,
# thickness, metal.
# Sources are globbed: one concept per file.
file(GLOB IVORYBILL_VOLUME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_volume ${IVORYBILL_VOLUME_SOURCES})
target_link_libraries(ivorybill_volume PUBLIC ivorybill_core nlohmann_json::nlohmann_json PRIVATE TBB::tbb)
# The mask edits file (mask_edits.cpp) is YAML; g++ 12 flags yaml-cpp 0.7's own node headers with a false
# -Wdangling-pointer positive.
target_link_libraries(ivorybill_volume PRIVATE yaml-cpp)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/mask_edits.cpp PROPERTIES COMPILE_OPTIONS -Wno-dangling-pointer)
