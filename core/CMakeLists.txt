add_library(hair_core
  src/attributes.cc
  src/check.cc
  src/curves.cc
  src/mesh.cc
  src/params.cc
)
add_library(hair::core ALIAS hair_core)
target_include_directories(hair_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hair_core PUBLIC Eigen3::Eigen PRIVATE hair_warnings TBB::tbb nanoflann::nanoflann)
