add_executable(hairdeform
  hairdeform/main.cc
  hairdeform/info.cc
)
target_compile_definitions(hairdeform PRIVATE HAIR_VERSION="${PROJECT_VERSION}")
target_link_libraries(hairdeform PRIVATE hair::core hair::io hair_warnings CLI11::CLI11
                                         nlohmann_json::nlohmann_json)
