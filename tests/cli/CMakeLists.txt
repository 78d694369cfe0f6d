# End-to-end tests of the `ivorybill` command: exit codes, messages, run directories.
ivorybill_add_tests(MODULE cli SOURCES cli_test.cpp view_command_test.cpp LIBS ivorybill_core ivorybill_io ivorybill_qa nlohmann_json::nlohmann_json)
add_dependencies(ivorybill_cli_tests ivorybill)
ivorybill_add_tests(MODULE cli NAME cli_slow SLOW SOURCES run_interrupted_test.cpp animation_mesh_slow_test.cpp sweep_slow_test.cpp disk_full_slow_test.cpp
  LIBS ivorybill_core ivorybill_io ivorybill_surface nlohmann_json::nlohmann_json)
add_dependencies(ivorybill_cli_slow_tests ivorybill)
ivorybill_add_tests(MODULE cli NAME cli_slurm SLOW RESOURCE_LOCK slurm SOURCES sweep_slurm_slow_test.cpp
  LIBS ivorybill_pipeline)
add_dependencies(ivorybill_cli_slurm_tests ivorybill)
