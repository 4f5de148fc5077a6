find_package(benchmark REQUIRED)
add_executable(deform_bench deform_bench.cc)
target_link_libraries(deform_bench PRIVATE hair::core hair::io hair::scene benchmark::benchmark TBB::tbb
                      PkgConfig::BLOSC)
