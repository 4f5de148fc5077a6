# The `hairdeform` Python module: nanobind over hair::core and hair::io. Built into
# <build>/python/hairdeform (the package's .py files beside the extension), so that tests run it
# from the build tree with PYTHONPATH=<build>/python; `pip install .` installs the same package.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS ${PROJECT_SOURCE_DIR}/.venv/bin/python)
  set(Python_EXECUTABLE ${PROJECT_SOURCE_DIR}/.venv/bin/python)
endif()
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR)
  execute_process(COMMAND ${Python_EXECUTABLE} -m nanobind --cmake_dir
                  OUTPUT_VARIABLE nanobind_DIR OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE nanobind_found)
  if(NOT nanobind_found EQUAL 0)
    message(FATAL_ERROR "HAIR_BUILD_PYTHON needs nanobind for ${Python_EXECUTABLE} "
                        "(scripts/setup.sh installs it into .venv)")
  endif()
endif()
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(hairdeform_python NB_STATIC src/module.cc)
set_target_properties(hairdeform_python PROPERTIES OUTPUT_NAME _hairdeform
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/hairdeform)
target_link_libraries(hairdeform_python PRIVATE hair::core hair::io)

set(HAIR_PYTHON_FILES __init__.py py.typed)
foreach(f ${HAIR_PYTHON_FILES})
  configure_file(hairdeform/${f} ${CMAKE_CURRENT_BINARY_DIR}/hairdeform/${f} COPYONLY)
endforeach()
# Type stubs generated from the built module (signatures and docstrings), for IDEs and mypy.
nanobind_add_stub(hairdeform_python_stub MODULE hairdeform._hairdeform
                  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/hairdeform/_hairdeform.pyi
                  PYTHON_PATH ${CMAKE_CURRENT_BINARY_DIR} DEPENDS hairdeform_python)
set(HAIR_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)

if(SKBUILD)
  install(TARGETS hairdeform_python LIBRARY DESTINATION hairdeform)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hairdeform/_hairdeform.pyi DESTINATION hairdeform)
  foreach(f ${HAIR_PYTHON_FILES})
    install(FILES hairdeform/${f} DESTINATION hairdeform)
  endforeach()
endif()
