# Config schema, stage registry, run directories, manifests and the runner.
configure_file(build_info.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/pipeline/build_info.h @ONLY)
# Stages are globbed: one file a stage.
file(GLOB IVORYBILL_STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stages/*.cpp)
add_library(ivorybill_pipeline
  option_value.cpp
  option_schema.cpp
  pipeline_config.cpp
  run_directory.cpp
  run_report_files.cpp
  runner.cpp
  stage_registry.cpp
  ${IVORYBILL_STAGE_SOURCES}
)
target_include_directories(ivorybill_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ivorybill_pipeline
  PUBLIC ivorybill_core ivorybill_io ivorybill_volume ivorybill_surface ivorybill_fem ivorybill_rig ivorybill_phantom ivorybill_qa yaml-cpp
         nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb meshoptimizer::meshoptimizer)
# g++ 12 flags yaml-cpp 0.7's own node headers with a false -Wdangling-pointer positive.
target_compile_options(ivorybill_pipeline PRIVATE -Wno-dangling-pointer)
