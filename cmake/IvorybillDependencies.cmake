# Third-party packages, all from Debian 12 (scripts/install_deps.sh). Found once here so every
# src/ target links the same imported targets. The packages' quirks: docs/building.md.
find_package(glm CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(yaml-cpp CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
# libdeflate 1.14 (whole-buffer inflation of gzip volumes, about twice zlib's speed; zlib still writes and
# takes the streams libdeflate cannot, src/io/gzip.h). Debian ships a pkg-config file but no CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate>=1.14)
add_library(libdeflate::libdeflate ALIAS PkgConfig::LIBDEFLATE)
find_package(TIFF REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
find_package(GDCM CONFIG REQUIRED PATHS /usr/lib/x86_64-linux-gnu/gdcm-3.0)
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel IOXML IOGeometry IOPLY IOImage FiltersCore FiltersGeneral FiltersModeling
  ImagingCore RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation InteractionStyle)
find_package(TBB CONFIG REQUIRED)
# OpenVDB's find module lives beside its library. TBB is found first: otherwise the module defines TBB's
# targets itself and TBB's config then stops with "Some (but not all) targets ... already defined".
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
# Ceres (joint-centre and symmetry fits; it also brings Eigen3::Eigen and glog::glog) and CGAL (mesh repair
# and contour caps; header-only, included by two files of src/surface).
find_package(Ceres REQUIRED)
find_package(CGAL CONFIG REQUIRED)
# TetGen 1.5 (Debian libtet1.5-dev): a plain library without a CMake package.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY tet REQUIRED)
add_library(tetgen::tetgen UNKNOWN IMPORTED)
set_target_properties(tetgen::tetgen PROPERTIES
  IMPORTED_LOCATION ${TETGEN_LIBRARY} INTERFACE_INCLUDE_DIRECTORIES ${TETGEN_INCLUDE_DIR}
  INTERFACE_COMPILE_DEFINITIONS TETLIBRARY)
# CHOLMOD (SuiteSparse, Debian libsuitesparse-dev, which Ceres already needs): the supernodal Cholesky of the
# FEM solver's tangent. Its headers live in include/suitesparse.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(suitesparse::cholmod UNKNOWN IMPORTED)
set_target_properties(suitesparse::cholmod PROPERTIES
  IMPORTED_LOCATION ${CHOLMOD_LIBRARY} INTERFACE_INCLUDE_DIRECTORIES ${CHOLMOD_INCLUDE_DIR})
# meshoptimizer ships no CMake config on Debian 12.
find_path(MESHOPTIMIZER_INCLUDE_DIR meshoptimizer.h REQUIRED)
find_library(MESHOPTIMIZER_LIBRARY meshoptimizer REQUIRED)
add_library(meshoptimizer::meshoptimizer UNKNOWN IMPORTED)
set_target_properties(meshoptimizer::meshoptimizer PROPERTIES
  IMPORTED_LOCATION ${MESHOPTIMIZER_LIBRARY} INTERFACE_INCLUDE_DIRECTORIES ${MESHOPTIMIZER_INCLUDE_DIR})
if(IVORYBILL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
