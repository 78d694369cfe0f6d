# Benchmarks (not part of ctest): tests/bench/run_reconstruct_bench.py builds and runs them.
add_executable(stock_vtk_reconstruct stock_vtk_reconstruct.cpp)
target_link_libraries(stock_vtk_reconstruct PRIVATE VTK::IOImage VTK::FiltersCore VTK::IOXML VTK::CommonDataModel)
set_target_properties(stock_vtk_reconstruct PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_executable(rig_registration_bench rig_registration_bench.cpp)
target_link_libraries(rig_registration_bench PRIVATE ivorybill_rig ivorybill_phantom ivorybill_surface Eigen3::Eigen TBB::tbb fmt::fmt)
set_target_properties(rig_registration_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# The volume algorithms against VTK's image filters; the two VTK modules are needed by this benchmark only.
find_package(VTK 9.1 REQUIRED COMPONENTS ImagingGeneral ImagingMorphological)
add_executable(volume_algorithms_bench volume_algorithms_bench.cpp)
target_link_libraries(volume_algorithms_bench PRIVATE ivorybill_volume ivorybill_phantom TBB::tbb
  VTK::CommonCore VTK::CommonDataModel VTK::ImagingGeneral VTK::ImagingMorphological)
set_target_properties(volume_algorithms_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# Reading gzip volumes: zlib streamed against libdeflate over the whole buffer (src/io/gzip.h).
add_executable(gzip_read_bench gzip_read_bench.cpp)
target_link_libraries(gzip_read_bench PRIVATE ivorybill_io)
set_target_properties(gzip_read_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# Feather removal on a phantom's files, any preset, scored against its tissue labels.
add_executable(feather_removal_bench feather_removal_bench.cpp)
target_link_libraries(feather_removal_bench PRIVATE ivorybill_io ivorybill_volume ivorybill_phantom)
set_target_properties(feather_removal_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# Whole-cycle wingbeat IK against the per-frame baseline on a rig.json (accuracy, jitter, honest sds, speed).
add_executable(wingbeat_ik_bench wingbeat_ik_bench.cpp)
target_link_libraries(wingbeat_ik_bench PRIVATE ivorybill_motion)
set_target_properties(wingbeat_ik_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# Skin deformation: the twisted tube's collapse under linear blending, roll joints and dual quaternions, and the
# speed of both blends (50 k vertices x 120 frames).
add_executable(skinning_bench skinning_bench.cpp)
target_link_libraries(skinning_bench PRIVATE ivorybill_motion)
set_target_properties(skinning_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# Bone-heat skinning weights against the nearest-bone baseline, on a synthetic 50 k-vertex skin or a real one.
add_executable(skin_weights_bench skin_weights_bench.cpp)
target_link_libraries(skin_weights_bench PRIVATE ivorybill_motion ivorybill_io)
set_target_properties(skin_weights_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
# The built-in FEM solver against ccx on the sample's right-wing patagium (the model of the fem slow test).
add_executable(patagium_solve_bench patagium_solve_bench.cpp)
target_link_libraries(patagium_solve_bench PRIVATE ivorybill_fem ivorybill_phantom ivorybill_test_support)
target_include_directories(patagium_solve_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/fem)
set_target_properties(patagium_solve_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
