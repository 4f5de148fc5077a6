add_executable(hjson_dump test_support/hjson_dump.cc)
target_include_directories(hjson_dump PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(hjson_dump PRIVATE hair::io)
