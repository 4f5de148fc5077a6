cmake_minimum_required(VERSION 3.25)
project(hairdeform VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HAIR_BUILD_TESTS "Build the GoogleTest suites and register them with ctest" ON)
option(HAIR_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HAIR_SANITIZE "Build with AddressSanitizer and UBSan (for the corrupt-input label)" OFF)
option(HAIR_WERROR "Treat warnings as errors" OFF)
set(HAIR_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "Folder with the shared third-party data (data/ and fixtures/), referenced by tests")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenEXR 3 REQUIRED)
# Debian's VTK links InteractionStyle against its MPI module: MPI::MPI_C must exist first.
find_package(MPI REQUIRED COMPONENTS C)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOImage RenderingCore
             RenderingOpenGL2 RenderingFreeType RenderingLabel InteractionStyle InteractionWidgets)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)

add_library(hair_warnings INTERFACE)
target_compile_options(hair_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)
if(HAIR_WERROR)
  target_compile_options(hair_warnings INTERFACE -Werror)
endif()
if(HAIR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(viewer)
add_subdirectory(apps)

if(HAIR_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(HAIR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
