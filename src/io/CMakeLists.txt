# File formats live here (and in qa) only. Sources are globbed because each reader is one file.
file(GLOB IVORYBILL_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ivorybill_io ${IVORYBILL_IO_SOURCES})
target_link_libraries(ivorybill_io
  PUBLIC ivorybill_core nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB libdeflate::libdeflate TIFF::TIFF gdcmMSFF gdcmDSED gdcmCommon VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOGeometry VTK::IOPLY)
