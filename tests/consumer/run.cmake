# ctest "install.consumer": configures hairdeform with only hair::core and hair::io (every other
# package made unfindable, so the build proves it needs none of them), builds and installs it,
# then builds tests/consumer against the installed tree with find_package(hairdeform) and runs it.
# Arguments: -DSOURCE_DIR=<checkout> -DWORK_DIR=<scratch> -DGENERATOR=<cmake generator>
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/run)
function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}")
  endif()
endfunction()
set(unfindable)
foreach(pkg VTK MPI OpenEXR Imath CLI11 GTest benchmark Python3)
  list(APPEND unfindable -DCMAKE_DISABLE_FIND_PACKAGE_${pkg}=ON)
endforeach()
step(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
     -DHAIR_WITH_VTK=OFF -DHAIR_WITH_OPENEXR=OFF -DHAIR_BUILD_VIEWER=OFF -DHAIR_BUILD_APPS=OFF
     -DHAIR_BUILD_TESTS=OFF -DHAIR_BUILD_BENCH=OFF -DHAIR_BUILD_PYTHON=OFF -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix
     ${unfindable})
step(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
step(${CMAKE_COMMAND} --install ${WORK_DIR}/build)
step(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/consumer -G ${GENERATOR}
     -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix ${unfindable})
step(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
execute_process(COMMAND ${WORK_DIR}/consumer/consumer ${WORK_DIR}/run RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer program failed (${rc})")
endif()
