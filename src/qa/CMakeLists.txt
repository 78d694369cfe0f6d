# Visual QA: offscreen VTK renders, slice overlays, charts and the HTML report. Sources are globbed.
file(GLOB IVORYBILL_QA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_qa ${IVORYBILL_QA_SOURCES})
target_link_libraries(ivorybill_qa PUBLIC ivorybill_core nlohmann_json::nlohmann_json)
