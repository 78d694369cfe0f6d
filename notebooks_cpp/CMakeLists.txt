# Executable notebooks: one concept each, built and run by the tests so none goes stale.
# Each takes the repository root as its only argument (to find data_samples/).
function(ivorybill_notebook name)
  add_executable(notebook_${name} ${name}.cpp)
  target_link_libraries(notebook_${name} PRIVATE ${ARGN})
  set_target_properties(notebook_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/notebooks)
  if(IVORYBILL_BUILD_TESTS)
    add_test(NAME notebook.${name} COMMAND notebook_${name} ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/notebooks/${name}_out)
    set_tests_properties(notebook.${name} PROPERTIES LABELS "notebooks;quick")
  endif()
endfunction()

ivorybill_notebook(01_reconstruct ivorybill_io ivorybill_volume ivorybill_surface ivorybill_phantom)
ivorybill_notebook(03_visual_qa ivorybill_io ivorybill_volume ivorybill_surface ivorybill_phantom ivorybill_qa)
ivorybill_notebook(02_animation_mesh ivorybill_io ivorybill_volume ivorybill_surface ivorybill_phantom ivorybill_fem)
ivorybill_notebook(04_joint_centres ivorybill_io ivorybill_phantom ivorybill_rig)
ivorybill_notebook(05_sweeps ivorybill_pipeline)
ivorybill_notebook(06_wingbeat ivorybill_motion)
ivorybill_notebook(07_skinning ivorybill_motion)
add_dependencies(notebook_05_sweeps ivorybill)  # the sweep's runs are ivorybill processes
ivorybill_notebook(08_patagium_fem ivorybill_fem ivorybill_io)
