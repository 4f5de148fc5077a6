# A project of its own that uses an installed hairdeform through find_package, as an embedding
# program (a DCC plug-in, a pipeline tool) would. Built and run by the ctest "install.consumer".
cmake_minimum_required(VERSION 3.25)
project(hairdeform_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(hairdeform 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE hair::core hair::io)
