set(HAIR_IO_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/blosc1.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/error.cc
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
)
# The writers that need a library of their own are compiled only when it is asked for; without
# them .vtp / .exr writing fails with a message naming the missing component.
set(hair_io_optional_libs)
if(HAIR_WITH_VTK)
  list(APPEND HAIR_IO_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/vtk_formats.cc)
  list(APPEND hair_io_optional_libs VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
endif()
if(HAIR_WITH_OPENEXR)
  list(APPEND HAIR_IO_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/exr.cc)
  list(APPEND hair_io_optional_libs OpenEXR::OpenEXR)
endif()
set(HAIR_IO_SOURCES ${HAIR_IO_SOURCES}
    CACHE INTERNAL "hair::io sources (also compiled into the sanitizer test build)")
set(HAIR_IO_DEFINITIONS HAIR_VERSION="${PROJECT_VERSION}" HAIR_IO_WITH_VTK=$<BOOL:${HAIR_WITH_VTK}>
    HAIR_IO_WITH_OPENEXR=$<BOOL:${HAIR_WITH_OPENEXR}>
    CACHE INTERNAL "hair::io compile definitions (also used by the sanitizer test build)")
add_library(hair_io ${HAIR_IO_SOURCES})
add_library(hair::io ALIAS hair_io)
set_target_properties(hair_io PROPERTIES EXPORT_NAME io)
target_include_directories(hair_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(hair_io PRIVATE ${HAIR_IO_DEFINITIONS})
target_link_libraries(hair_io
  PUBLIC hair_core
  PRIVATE $<BUILD_INTERFACE:hair_warnings> TBB::tbb PkgConfig::BLOSC PkgConfig::LZ4 PkgConfig::ZSTD
          nlohmann_json::nlohmann_json
          ${hair_io_optional_libs})
