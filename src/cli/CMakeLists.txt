# The `ivorybill` command (thin: flags, progress display, exit codes).
add_executable(ivorybill main.cpp pipeline_commands.cpp phantom_command.cpp view_command.cpp report_command.cpp sweep_command.cpp progress_display.cpp)
target_link_libraries(ivorybill PRIVATE ivorybill_pipeline ivorybill_phantom ivorybill_io CLI11::CLI11 TBB::tbb glog::glog)
