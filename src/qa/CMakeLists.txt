# Visual QA: offscreen VTK renders, slice overlays, charts and the HTML report. Sources are globbed.
file(GLOB IVORYBILL_QA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_qa ${IVORYBILL_QA_SOURCES})
target_link_libraries(ivorybill_qa
  PUBLIC ivorybill_core nlohmann_json::nlohmann_json glm::glm
  PRIVATE fmt::fmt X11::X11
    VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOImage VTK::FiltersCore
    VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingAnnotation VTK::InteractionStyle)
# Without this the object factories (vtkRenderWindow -> vtkXOpenGLRenderWindow, text rendering) are not
# registered and renders come out blank (VTK's CMake API, vtk_module_autoinit; docs/building.md).
vtk_module_autoinit(TARGETS ivorybill_qa MODULES
  VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingAnnotation VTK::InteractionStyle)
