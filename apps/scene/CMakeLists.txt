add_library(hair_scene src/demo_scene.cc)
add_library(hair::scene ALIAS hair_scene)
target_include_directories(hair_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hair_scene PUBLIC hair::core PRIVATE hair_warnings)
