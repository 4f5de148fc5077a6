set(HAIR_IO_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/exr.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/file_util.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/formats.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/frames.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/hair_formats.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/hjson.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/houdini_read.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/houdini_write.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/params_io.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/scf.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/text_formats.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/usd_read.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/usd_write.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/vtk_formats.cc
  CACHE INTERNAL "hair::io sources (also compiled into the sanitizer test build)")
add_library(hair_io ${HAIR_IO_SOURCES})
add_library(hair::io ALIAS hair_io)
target_include_directories(hair_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(hair_io PRIVATE HAIR_VERSION="${PROJECT_VERSION}")
target_link_libraries(hair_io
  PUBLIC hair::core
  PRIVATE hair_warnings TBB::tbb PkgConfig::BLOSC OpenEXR::OpenEXR nlohmann_json::nlohmann_json
          VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
