add_library(hair_viewer src/preview.cc src/viewer.cc)
add_library(hair::viewer ALIAS hair_viewer)
target_include_directories(hair_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hair_viewer
  PUBLIC hair::core
  PRIVATE hair_warnings VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore VTK::RenderingOpenGL2
          VTK::RenderingFreeType VTK::RenderingLabel VTK::InteractionStyle VTK::InteractionWidgets
          VTK::IOImage)
vtk_module_autoinit(TARGETS hair_viewer MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
                    VTK::InteractionStyle)
