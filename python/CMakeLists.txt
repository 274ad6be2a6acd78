# The Python module `stereobs`: a package in build/python/stereobs, the compiled part
# (_stereobs) beside its Python part. Use it with PYTHONPATH=build/python /usr/bin/python3.
set(STEREOBS_PY_DIR ${CMAKE_BINARY_DIR}/python/stereobs)
pybind11_add_module(_stereobs module.cpp)
target_link_libraries(_stereobs PRIVATE stereobs stereobs_warnings)
# Where scripts/report.py is, for report().
target_compile_definitions(_stereobs PRIVATE STEREOBS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(_stereobs PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${STEREOBS_PY_DIR})

# The package's Python files (its code, type stubs and their marker) beside the module.
set(STEREOBS_PY_FILES __init__.py __init__.pyi py.typed)
set(STEREOBS_PY_OUTPUTS)
foreach(f ${STEREOBS_PY_FILES})
  add_custom_command(
    OUTPUT ${STEREOBS_PY_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/stereobs/${f} ${STEREOBS_PY_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stereobs/${f})
  list(APPEND STEREOBS_PY_OUTPUTS ${STEREOBS_PY_DIR}/${f})
endforeach()
add_custom_target(stereobs_python ALL DEPENDS ${STEREOBS_PY_OUTPUTS} _stereobs)

if(STEREOBS_BUILD_TESTS)
  add_test(NAME python.pytest
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;STEREOBS_CLI=$<TARGET_FILE:stereobs_cli>;STEREOBS_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 900)
endif()
