find_package(GTest REQUIRED)
include(GoogleTest)

add_library(hair_test_support STATIC test_support/shared_data.cc)
target_include_directories(hair_test_support PUBLIC test_support)
target_compile_definitions(hair_test_support PUBLIC HAIR_SHARED_DIR="${HAIR_SHARED_DIR}")
target_link_libraries(hair_test_support PUBLIC hair::io GTest::gtest)

# One test program per module; `io` tests may use io's private headers.
add_executable(core_tests
  core/attributes_test.cc
  core/curves_test.cc
  core/params_test.cc
)
target_link_libraries(core_tests PRIVATE hair::core hair_test_support GTest::gtest_main)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "core")

add_executable(io_tests
  io/formats_test.cc
  io/frames_test.cc
  io/houdini_test.cc
)
target_include_directories(io_tests PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(io_tests PRIVATE hair::io hair_test_support GTest::gtest_main)
gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "io")

add_executable(corrupt_tests io/corrupt_test.cc)
target_include_directories(corrupt_tests PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(corrupt_tests PRIVATE hair::io hair_test_support GTest::gtest_main)
gtest_discover_tests(corrupt_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "corrupt")

add_executable(hjson_dump test_support/hjson_dump.cc)
target_include_directories(hjson_dump PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(hjson_dump PRIVATE hair::io)
