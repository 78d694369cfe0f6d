# The synthetic woodpecker specimen with ground truth (ivorybill phantom).
file(GLOB IVORYBILL_PHANTOM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_phantom ${IVORYBILL_PHANTOM_SOURCES})
target_link_libraries(ivorybill_phantom PUBLIC ivorybill_core nlohmann_json::nlohmann_json PRIVATE TBB::tbb)
