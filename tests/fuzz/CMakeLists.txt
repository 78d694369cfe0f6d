# libFuzzer targets, one per reader (docs/building.md, "Fuzzing"). Configured only with -DIVORYBILL_FUZZ=ON and
# clang (scripts/fuzz.sh does both, in build-fuzz/). The libraries are compiled with -fsanitize=fuzzer-no-link,
# address,undefined (top-level CMakeLists.txt); the targets are linked with -fsanitize=fuzzer. A target builds
# only the libraries its reader needs: the io targets need neither CGAL nor the renderer; only the two config
# targets need the pipeline library (its stage registry), and with it everything.
add_library(ivorybill_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(ivorybill_fuzz_support PUBLIC ivorybill_io ivorybill_core PRIVATE ZLIB::ZLIB)

# The marker readers of src/motion without the rest of the motion library (which links the rig, and through
# it the surface library and CGAL).
add_library(ivorybill_fuzz_markers STATIC
  ${PROJECT_SOURCE_DIR}/src/motion/marker_csv.cpp
  ${PROJECT_SOURCE_DIR}/src/motion/marker_series.cpp
  ${PROJECT_SOURCE_DIR}/src/motion/trc_file.cpp)
target_link_libraries(ivorybill_fuzz_markers PUBLIC ivorybill_core glm::glm PRIVATE fmt::fmt)

# The patagium's materials reader of src/fem without the rest of the FEM library (TetGen, CHOLMOD, the volume
# library): it needs yaml-cpp and the FEM model's value types only.
add_library(ivorybill_fuzz_patagium_materials STATIC ${PROJECT_SOURCE_DIR}/src/fem/patagium_materials.cpp)
target_link_libraries(ivorybill_fuzz_patagium_materials PUBLIC ivorybill_core glm::glm nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp fmt::fmt)

add_library(ivorybill_fuzz_config_fixture STATIC config_fixture.cpp)
target_link_libraries(ivorybill_fuzz_config_fixture PUBLIC ivorybill_fuzz_support)
target_compile_definitions(ivorybill_fuzz_config_fixture PRIVATE IVORYBILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

set(IVORYBILL_FUZZ_CORPUS_DIR ${CMAKE_BINARY_DIR}/corpus)
add_custom_target(ivorybill_fuzzers)
# The corpus every seed test reads: scripts/fuzz_corpus.sh collects data_samples/, pipelines/, configs/ and
# the seeds tests/fuzz/make_seeds.py writes into build-fuzz/corpus/<target>/.
add_test(NAME fuzz_corpus COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz_corpus.sh ${IVORYBILL_FUZZ_CORPUS_DIR})
set_tests_properties(fuzz_corpus PROPERTIES FIXTURES_SETUP fuzz_corpus LABELS fuzz)

# ivorybill_add_fuzzer(NAME source-stem LIBS targets...): the executable fuzz_<name> and the ctest
# fuzz_<name>_seeds, which runs it once over its seed corpus (-runs=0: every file once, no mutation), so a
# seed that crashes fails the suite.
function(ivorybill_add_fuzzer)
  cmake_parse_arguments(F "" "NAME" "LIBS" ${ARGN})
  set(exe fuzz_${F_NAME})
  add_executable(${exe} ${exe}.cpp)
  target_link_libraries(${exe} PRIVATE ivorybill_fuzz_support ${F_LIBS})
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(ivorybill_fuzzers ${exe})
  add_test(NAME ${exe}_seeds COMMAND ${exe} -runs=0 -rss_limit_mb=2048 -timeout=10 ${IVORYBILL_FUZZ_CORPUS_DIR}/${F_NAME})
  set_tests_properties(${exe}_seeds PROPERTIES FIXTURES_REQUIRED fuzz_corpus LABELS fuzz
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizers/lsan.supp")
endfunction()

ivorybill_add_fuzzer(NAME nrrd)
ivorybill_add_fuzzer(NAME nhdr)
ivorybill_add_fuzzer(NAME metaimage)
ivorybill_add_fuzzer(NAME nifti)
ivorybill_add_fuzzer(NAME vti)
ivorybill_add_fuzzer(NAME dicom)
ivorybill_add_fuzzer(NAME tiff)
ivorybill_add_fuzzer(NAME raw_sidecar)
ivorybill_add_fuzzer(NAME slicer_markups)
ivorybill_add_fuzzer(NAME vtp)
ivorybill_add_fuzzer(NAME trc LIBS ivorybill_fuzz_markers)
ivorybill_add_fuzzer(NAME marker_csv LIBS ivorybill_fuzz_markers)
ivorybill_add_fuzzer(NAME gmsh_msh LIBS ivorybill_fem)
ivorybill_add_fuzzer(NAME calculix_dat LIBS ivorybill_fem)
ivorybill_add_fuzzer(NAME patagium_materials LIBS ivorybill_fuzz_patagium_materials)
ivorybill_add_fuzzer(NAME pipeline_config LIBS ivorybill_fuzz_config_fixture ivorybill_pipeline)
ivorybill_add_fuzzer(NAME sweep_config LIBS ivorybill_fuzz_config_fixture ivorybill_pipeline)
