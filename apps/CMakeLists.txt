add_subdirectory(scene)

find_package(OpenSSL REQUIRED COMPONENTS Crypto)

add_executable(hairdeform
  hairdeform/content_hash.cc
  hairdeform/demo.cc
  hairdeform/info.cc
  hairdeform/main.cc
  hairdeform/pipeline.cc
  hairdeform/real_scenes.cc
)
target_compile_definitions(hairdeform PRIVATE HAIR_VERSION="${PROJECT_VERSION}" HAIR_DATA_DIR="${HAIR_DATA_DIR}")
target_link_libraries(hairdeform PRIVATE hair::core hair::io hair::scene hair::viewer hair_warnings CLI11::CLI11 TBB::tbb
                                         nlohmann_json::nlohmann_json OpenSSL::Crypto)

add_executable(hairdeform-view hairdeform-view/main.cc)
target_link_libraries(hairdeform-view PRIVATE hair::core hair::io hair::viewer hair_warnings CLI11::CLI11)
