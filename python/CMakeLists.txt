# The Python package `rabrl` (docs/python.md): the extension module _rabrl and the pure-Python
# files, assembled in ${CMAKE_BINARY_DIR}/python/rabrl (PYTHONPATH=build/python imports it) and
# installed by `cmake --install` under the prefix's lib/python3.X/site-packages/rabrl (the user
# site when the prefix is ~/.local).
# NO_EXTRAS: no link-time optimisation (the work is in the static libraries, built without it).
pybind11_add_module(_rabrl NO_EXTRAS src/bindings.cpp)
target_link_libraries(_rabrl PRIVATE rabrl_io)
set(RABRL_PY_DIR ${CMAKE_BINARY_DIR}/python/rabrl)
set_target_properties(_rabrl PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${RABRL_PY_DIR})
foreach(f __init__.py _rabrl.pyi py.typed)
  configure_file(rabrl/${f} ${RABRL_PY_DIR}/${f} COPYONLY)
endforeach()
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c
          "import sysconfig; print(sysconfig.get_path('platlib', 'posix_user', {'userbase': ''})[1:])"
  OUTPUT_VARIABLE RABRL_PY_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
set(RABRL_PY_INSTALL_DIR ${RABRL_PY_SITE}/rabrl CACHE STRING
    "Where `cmake --install` puts the Python package, relative to the prefix")
install(TARGETS _rabrl LIBRARY DESTINATION ${RABRL_PY_INSTALL_DIR} COMPONENT python)
install(FILES rabrl/__init__.py rabrl/_rabrl.pyi rabrl/py.typed
        DESTINATION ${RABRL_PY_INSTALL_DIR} COMPONENT python)

if(RABRL_BUILD_TESTS)
  # pytest without its cache (it would write into the source tree).
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;RABRL_BINARY=$<TARGET_FILE:rabrl_cli>;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python.install
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_test.sh ${CMAKE_BINARY_DIR}
                   ${Python3_EXECUTABLE})
endif()
