add_library(ivorybill_core
  atomic_file.cpp
  contained_path.cpp
  hash.cpp
  label_boxes.cpp
  memory.cpp
  progress.cpp
  text.cpp
  tri_mesh.cpp
)
target_include_directories(ivorybill_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(ivorybill_core PUBLIC glm::glm fmt::fmt PRIVATE OpenSSL::Crypto)
target_compile_definitions(ivorybill_core PUBLIC IVORYBILL_VERSION="${PROJECT_VERSION}")
