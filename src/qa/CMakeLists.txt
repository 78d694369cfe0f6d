# Visual QA: reports now; offscreen VTK renders and charts join in later issues.
add_library(ivorybill_qa run_report.cpp)
target_link_libraries(ivorybill_qa PUBLIC ivorybill_core nlohmann_json::nlohmann_json)
