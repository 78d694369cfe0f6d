# Config schema, stage registry, run directories, manifests and the runner.
configure_file(build_info.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/pipeline/build_info.h @ONLY)
add_library(ivorybill_pipeline
  option_value.cpp
  option_schema.cpp
  pipeline_config.cpp
  run_directory.cpp
  run_report_files.cpp
  runner.cpp
  stage_registry.cpp
  stages/load.cpp
  stages/hu_statistics.cpp
  stages/thresholds.cpp
  stages/masks.cpp
  stages/surfaces.cpp
  stages/surface_metrics.cpp
  stages/qa_images.cpp
)
target_include_directories(ivorybill_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ivorybill_pipeline
  PUBLIC ivorybill_core ivorybill_io ivorybill_volume ivorybill_surface ivorybill_phantom ivorybill_qa yaml-cpp
         nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb meshoptimizer::meshoptimizer)
# g++ 12 flags yaml-cpp 0.7's own node headers with a false -Wdangling-pointer positive.
target_compile_options(ivorybill_pipeline PRIVATE -Wno-dangling-pointer)
