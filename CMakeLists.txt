cmake_minimum_required(VERSION 3.25)
project(hairdeform VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Components. hair::core and hair::io always build and need only Eigen, TBB, nanoflann, LZ4,
# zstd, blosc and nlohmann-json; everything else is optional (docs/DESIGN.md, "Build").
option(HAIR_WITH_VTK "hair::io writes .vtp (VTK); needed by the viewer" ON)
option(HAIR_WITH_OPENEXR "hair::io writes .exr previews (OpenEXR)" ON)
option(HAIR_BUILD_VIEWER "Build hair::viewer and hairdeform-view (VTK)" ON)
option(HAIR_BUILD_APPS "Build the hairdeform command and the demo scenes (CLI11)" ON)
option(HAIR_BUILD_TESTS "Build the GoogleTest suites and register every check with ctest" ON)
option(HAIR_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HAIR_BUILD_PYTHON "Build the hairdeform Python module (nanobind; scripts/setup.sh installs it in .venv)" ON)
option(HAIR_SANITIZE "Build with AddressSanitizer and UBSan (for the corrupt-input label)" OFF)
option(HAIR_UBSAN "Build with UBSan, every report fatal (scripts/test.sh runs the whole suite so)" OFF)
option(HAIR_WERROR "Treat warnings as errors" OFF)
option(HAIR_BUILD_FUZZ "Build the readers' libFuzzer targets (clang; tests/fuzz, scripts/fuzz.sh)" OFF)
set(HAIR_DATA_DIR "${PROJECT_SOURCE_DIR}/data" CACHE PATH
    "Folder with the third-party data (data/ of the checkout) the tests and real-data scenes read")

if(HAIR_BUILD_VIEWER AND NOT HAIR_WITH_VTK)
  message(FATAL_ERROR "HAIR_BUILD_VIEWER needs HAIR_WITH_VTK")
endif()
if(HAIR_BUILD_TESTS AND NOT (HAIR_BUILD_APPS AND HAIR_BUILD_VIEWER AND HAIR_WITH_OPENEXR AND
                              HAIR_BUILD_PYTHON))
  message(FATAL_ERROR "HAIR_BUILD_TESTS checks every component: it needs HAIR_BUILD_APPS, "
                      "HAIR_BUILD_VIEWER, HAIR_WITH_OPENEXR and HAIR_BUILD_PYTHON (or turn the "
                      "tests off)")
endif()
if(HAIR_BUILD_BENCH AND NOT HAIR_BUILD_APPS)
  message(FATAL_ERROR "HAIR_BUILD_BENCH uses the demo scene of the apps: it needs HAIR_BUILD_APPS")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
if(HAIR_WITH_OPENEXR)
  find_package(OpenEXR 3 REQUIRED)
endif()
if(HAIR_WITH_VTK)
  # Debian's VTK links InteractionStyle against its MPI module: MPI::MPI_C must exist first.
  find_package(MPI REQUIRED COMPONENTS C)
  set(hair_vtk_components CommonCore CommonDataModel IOXML)
  if(HAIR_BUILD_VIEWER)
    list(APPEND hair_vtk_components IOImage RenderingCore RenderingOpenGL2 RenderingFreeType
         RenderingLabel InteractionStyle InteractionWidgets)
  endif()
  find_package(VTK 9.1 REQUIRED COMPONENTS ${hair_vtk_components})
endif()
if(HAIR_BUILD_APPS)
  find_package(CLI11 REQUIRED)
endif()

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

if(HAIR_UBSAN AND NOT HAIR_SANITIZE)
  # Undefined behaviour anywhere in a test stops it with the report (-fno-sanitize-recover), so a
  # test that reaches UB fails instead of printing a line nobody reads.
  add_compile_options(-fsanitize=undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=undefined)
endif()

if(HAIR_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HAIR_BUILD_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Everything is instrumented for coverage and checked by AddressSanitizer and UBSan; a UBSan
  # report stops the run like a crash.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
# The Python module links the static libraries into a shared object.
if(HAIR_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
add_subdirectory(core)
add_subdirectory(io)
if(HAIR_BUILD_VIEWER)
  add_subdirectory(viewer)
endif()
if(HAIR_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(HAIR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HAIR_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(HAIR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HAIR_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Install: the libraries, their public headers and a package configuration, so that another
# CMake project can find_package(hairdeform) and link hair::core and hair::io. A wheel
# (scikit-build-core, pyproject.toml) installs only the Python package (python/CMakeLists.txt).
if(SKBUILD)
  return()
endif()
include(CMakePackageConfigHelpers)
install(TARGETS hair_core hair_io EXPORT hairdeformTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY core/include/ io/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(hair_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/hairdeform)
install(EXPORT hairdeformTargets NAMESPACE hair:: DESTINATION ${hair_cmake_dir})
configure_package_config_file(cmake/hairdeformConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hairdeformConfig.cmake INSTALL_DESTINATION ${hair_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hairdeformConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hairdeformConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/hairdeformConfigVersion.cmake DESTINATION ${hair_cmake_dir})
if(HAIR_BUILD_APPS)
  install(TARGETS hairdeform RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(HAIR_BUILD_VIEWER)
  install(TARGETS hairdeform-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
