ivorybill_add_tests(MODULE pipeline
  SOURCES pipeline_config_test.cpp run_directory_test.cpp runner_test.cpp run_report_files_test.cpp rig_stage_test.cpp
  LIBS ivorybill_pipeline)
