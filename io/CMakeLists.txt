add_library(hair_io
  src/file_util.cc
  src/formats.cc
  src/frames.cc
  src/geometry.cc
  src/hair_formats.cc
  src/hjson.cc
  src/houdini_read.cc
  src/houdini_write.cc
  src/params_io.cc
  src/scf.cc
  src/text_formats.cc
  src/vtk_formats.cc
)
add_library(hair::io ALIAS hair_io)
target_include_directories(hair_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(hair_io PRIVATE HAIR_VERSION="${PROJECT_VERSION}")
target_link_libraries(hair_io
  PUBLIC hair::core
  PRIVATE hair_warnings PkgConfig::BLOSC nlohmann_json::nlohmann_json
          VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
