set(HAIR_CORE_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/attributes.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/capture.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/deform.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/guides.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/spatial_index.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/velocity.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/check.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/curves.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/mesh.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/node.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/params.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/skin.cc
  CACHE INTERNAL "hair::core sources (also compiled into the sanitizer test build)")
add_library(hair_core ${HAIR_CORE_SOURCES})
add_library(hair::core ALIAS hair_core)
target_include_directories(hair_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hair_core PUBLIC Eigen3::Eigen PRIVATE hair_warnings TBB::tbb nanoflann::nanoflann)
