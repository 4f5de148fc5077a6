find_package(GTest REQUIRED)
include(GoogleTest)

add_library(hair_test_support STATIC test_support/test_data.cc)
target_include_directories(hair_test_support PUBLIC test_support)
target_compile_definitions(hair_test_support PUBLIC HAIR_DATA_DIR="${HAIR_DATA_DIR}")
target_link_libraries(hair_test_support PUBLIC hair::io GTest::gtest)

# One test program per module; `io` tests may use io's private headers, and core's its own.
add_executable(core_tests
  core/attributes_test.cc
  core/capture_test.cc
  core/curves_test.cc
  core/deform_test.cc
  core/golden_test.cc
  core/guides_test.cc
  core/large_pages_test.cc
  core/node_test.cc
  core/params_test.cc
  core/reference_test.cc
  core/skin_test.cc
  core/stream_test.cc
  core/text_test.cc
  core/velocity_test.cc
)
# (stream_test.cc reads core's private blend.h and line_storage.h.)
target_include_directories(core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_compile_definitions(core_tests PRIVATE HAIR_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden")
target_link_libraries(core_tests PRIVATE hair::core hair::scene hair_test_support GTest::gtest_main TBB::tbb)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "core")

add_executable(io_tests
  io/blosc1_test.cc
  io/formats_test.cc
  io/frames_test.cc
  io/houdini_test.cc
  io/round_trip_test.cc
  io/usd_test.cc
)
target_include_directories(io_tests PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(io_tests PRIVATE hair::io hair_test_support GTest::gtest_main TBB::tbb PkgConfig::BLOSC
                      VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "io")

add_executable(corrupt_tests io/corrupt_test.cc)
target_include_directories(corrupt_tests PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(corrupt_tests PRIVATE hair::io hair_test_support GTest::gtest_main)
gtest_discover_tests(corrupt_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "corrupt")

add_executable(hjson_dump test_support/hjson_dump.cc)
target_include_directories(hjson_dump PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(hjson_dump PRIVATE hair::io)
add_executable(scf_pack test_support/scf_pack.cc)
target_include_directories(scf_pack PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_link_libraries(scf_pack PRIVATE hair::io)

# The corrupt-input tests again under AddressSanitizer + UBSan, with core and io compiled with
# the sanitizers too (label "asan").
option(HAIR_ASAN_TESTS "Also build the corrupt-input tests with AddressSanitizer" ON)
if(HAIR_ASAN_TESTS AND NOT HAIR_SANITIZE)
  set(hair_asan_flags -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  hair_kernel_source_flags()
  add_library(hair_asan_lib STATIC ${HAIR_CORE_SOURCES} ${HAIR_IO_SOURCES} test_support/test_data.cc)
  target_include_directories(hair_asan_lib PUBLIC ${PROJECT_SOURCE_DIR}/core/include
                             ${PROJECT_SOURCE_DIR}/io/include ${PROJECT_SOURCE_DIR}/io/src test_support)
  target_compile_definitions(hair_asan_lib PUBLIC ${HAIR_IO_DEFINITIONS} HAIR_DATA_DIR="${HAIR_DATA_DIR}")
  target_compile_options(hair_asan_lib PUBLIC ${hair_asan_flags})
  target_link_options(hair_asan_lib PUBLIC ${hair_asan_flags})
  target_link_libraries(hair_asan_lib PUBLIC Eigen3::Eigen GTest::gtest PkgConfig::BLOSC PkgConfig::LZ4 PkgConfig::ZSTD
                        nlohmann_json::nlohmann_json OpenEXR::OpenEXR VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
  add_executable(corrupt_tests_asan io/corrupt_test.cc)
  target_link_libraries(corrupt_tests_asan PRIVATE hair_asan_lib GTest::gtest_main)
  gtest_discover_tests(corrupt_tests_asan DISCOVERY_TIMEOUT 120 TEST_SUFFIX ".asan"
                       PROPERTIES LABELS "asan")
endif()

# End-to-end checks through the command line and real third-party clients.
find_program(HAIR_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME cli.end_to_end
         COMMAND ${HAIR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_test.py
                 $<TARGET_FILE:hairdeform> ${HAIR_DATA_DIR})
set_tests_properties(cli.end_to_end PROPERTIES LABELS "cli")
# The readers' libFuzzer targets (clang, ASan + UBSan; scripts/fuzz.sh builds them in
# build/fuzz): each replays its regression corpus (tests/fuzz/corpus/) and fuzzes for 10 s.
set(hair_fuzz_readers geo bgeo bgeo_sc usda obj tfx tfxmesh hair pc2 params)
add_test(NAME fuzz.build COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --build-only)
set_tests_properties(fuzz.build PROPERTIES FIXTURES_SETUP fuzz_build LABELS "fuzz" TIMEOUT 1800)
foreach(reader IN LISTS hair_fuzz_readers)
  add_test(NAME fuzz.${reader}
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --targets ${reader} --seconds 10)
  set_tests_properties(fuzz.${reader} PROPERTIES FIXTURES_REQUIRED fuzz_build LABELS "fuzz"
                       TIMEOUT 300)
endforeach()

# Faults survived: disk full (a tmpfs it mounts, as root), file-size limit, SIGTERM/SIGKILL
# mid-run, an input frame going away, four runs into one folder.
add_test(NAME reliability.faults
         COMMAND ${HAIR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reliability/faults_test.py
                 $<TARGET_FILE:hairdeform>)
set_tests_properties(reliability.faults PROPERTIES LABELS "reliability;cli" TIMEOUT 900)

# A 100 MB line, 10^6 nested brackets, counts of 2^31, per reader: no hang, bounded memory,
# one clean line.
add_test(NAME reliability.adversarial
         COMMAND ${HAIR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reliability/adversarial_test.py
                 $<TARGET_FILE:hairdeform>)
set_tests_properties(reliability.adversarial PROPERTIES LABELS "reliability;cli" TIMEOUT 900)

# Mutated files of every readable format: each failure is one clean line naming the file.
add_test(NAME reliability.messages
         COMMAND ${HAIR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reliability/messages_test.py
                 $<TARGET_FILE:hairdeform> ${HAIR_DATA_DIR} --cases 200)
set_tests_properties(reliability.messages PROPERTIES LABELS "reliability;cli" TIMEOUT 900)
add_test(NAME python.vtk_reads_vtp_and_pvd
         COMMAND ${HAIR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/check_vtp.py
                 $<TARGET_FILE:hairdeform> ${HAIR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/vtp_check)
set_tests_properties(python.vtk_reads_vtp_and_pvd PROPERTIES LABELS "client")

find_program(HAIR_XVFB_RUN xvfb-run)
if(HAIR_XVFB_RUN)
  add_test(NAME viewer.offscreen_screenshots
           COMMAND ${HAIR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/check_viewer.py
                   $<TARGET_FILE:hairdeform> $<TARGET_FILE:hairdeform-view> ${CMAKE_CURRENT_BINARY_DIR}/viewer_check)
  set_tests_properties(viewer.offscreen_screenshots PROPERTIES LABELS "viewer" TIMEOUT 600)
else()
  message(SEND_ERROR "xvfb-run not found: the viewer tests need it (scripts/setup.sh installs xvfb)")
endif()

# Its own program: it replaces the global operator new to count allocations.
add_executable(allocation_tests core/allocation_test.cc)
target_link_libraries(allocation_tests PRIVATE hair::core hair_test_support GTest::gtest_main)
gtest_discover_tests(allocation_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "core")
# Checks with Python packages from PyPI (usd-core, OpenEXR) in the .venv scripts/setup.sh makes.
set(HAIR_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
if(NOT EXISTS ${HAIR_VENV_PYTHON})
  message(SEND_ERROR "${HAIR_VENV_PYTHON} not found: run scripts/setup.sh (it makes the .venv with usd-core and OpenEXR)")
endif()
add_test(NAME python.usd_core_reads_usda
         COMMAND ${HAIR_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/check_usd.py
                 $<TARGET_FILE:hairdeform> ${HAIR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/usd_check)
set_tests_properties(python.usd_core_reads_usda PROPERTIES LABELS "client" TIMEOUT 300)
if(HAIR_XVFB_RUN)
  add_test(NAME python.openexr_reads_previews
           COMMAND ${HAIR_XVFB_RUN} -a ${HAIR_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/check_exr.py
                   $<TARGET_FILE:hairdeform> ${CMAKE_CURRENT_BINARY_DIR}/exr_check)
  set_tests_properties(python.openexr_reads_previews PROPERTIES LABELS "client" TIMEOUT 300)
endif()

# The Python module (python/) against the command line: pytest in the .venv, on the build tree.
if(HAIR_BUILD_PYTHON)
  add_test(NAME python.module
           COMMAND ${HAIR_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/python/tests --basetemp=${CMAKE_CURRENT_BINARY_DIR}/python_module)
  set_tests_properties(python.module PROPERTIES LABELS "python" TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${HAIR_PYTHON_PACKAGE_DIR};HAIRDEFORM_CLI=$<TARGET_FILE:hairdeform>")
  add_test(NAME python.readme_example
           COMMAND ${HAIR_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/python/tests/run_readme_example.py
                   ${PROJECT_SOURCE_DIR}/README.md $<TARGET_FILE:hairdeform>
                   ${CMAKE_CURRENT_BINARY_DIR}/readme_example)
  set_tests_properties(python.readme_example PROPERTIES LABELS "python" TIMEOUT 300
                       ENVIRONMENT "PYTHONPATH=${HAIR_PYTHON_PACKAGE_DIR}")
  # The Blender add-on (blender/) headless in bpy, against the command line.
  add_test(NAME blender.addon
           COMMAND ${HAIR_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/blender/tests --basetemp=${CMAKE_CURRENT_BINARY_DIR}/blender_addon)
  set_tests_properties(blender.addon PROPERTIES LABELS "python;client" TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${HAIR_PYTHON_PACKAGE_DIR}:${PROJECT_SOURCE_DIR}/blender;HAIRDEFORM_CLI=$<TARGET_FILE:hairdeform>")
  add_test(NAME blender.readme_example
           COMMAND ${HAIR_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/python/tests/run_readme_example.py
                   ${PROJECT_SOURCE_DIR}/README.md $<TARGET_FILE:hairdeform>
                   ${CMAKE_CURRENT_BINARY_DIR}/blender_readme_example blender)
  set_tests_properties(blender.readme_example PROPERTIES LABELS "python;client" TIMEOUT 300
                       ENVIRONMENT "PYTHONPATH=${HAIR_PYTHON_PACKAGE_DIR}:${PROJECT_SOURCE_DIR}/blender")
  # The packages as users get them: `pip install .` into a fresh venv, and the extension .zip
  # installed by Blender itself. Each builds the module from source with pip (a few minutes).
  add_test(NAME python.pip_install
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/check_pip_install.sh ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:hairdeform> ${CMAKE_CURRENT_BINARY_DIR}/pip_install)
  set_tests_properties(python.pip_install PROPERTIES LABELS "python;package" TIMEOUT 1200)
  add_test(NAME blender.extension
           COMMAND bash ${PROJECT_SOURCE_DIR}/blender/tests/check_extension.sh ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:hairdeform> ${CMAKE_CURRENT_BINARY_DIR}/blender_extension)
  set_tests_properties(blender.extension PROPERTIES LABELS "python;client;package" TIMEOUT 1200)
endif()

# The farm job (jobs/hairdeform.openjd.yaml) run by openjd-cli in chunks: byte-identical to one run.
add_test(NAME farm.openjd
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/check_openjd.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:hairdeform> ${CMAKE_CURRENT_BINARY_DIR}/farm_openjd)
set_tests_properties(farm.openjd PROPERTIES LABELS "farm;client" TIMEOUT 600)
# The SLURM array job (jobs/hairdeform.slurm.sh) on a single-node SLURM the test starts and stops.
add_test(NAME farm.slurm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/check_slurm.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:hairdeform> ${CMAKE_CURRENT_BINARY_DIR}/farm_slurm)
set_tests_properties(farm.slurm PROPERTIES LABELS "farm;client" TIMEOUT 600)

# hair::core + hair::io alone, installed and used by another CMake project (find_package).
add_test(NAME install.consumer
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_check -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install.consumer PROPERTIES LABELS "install" TIMEOUT 1200)

# Every C++ file formatted by the repository's .clang-format.
find_program(HAIR_CLANG_FORMAT NAMES clang-format REQUIRED)
add_test(NAME format.clang_format
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DCLANG_FORMAT=${HAIR_CLANG_FORMAT}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/format/check.cmake)
set_tests_properties(format.clang_format PROPERTIES LABELS "format")
