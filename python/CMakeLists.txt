# The Python package `contrail` (docs/python.md): the pybind11 extension
# contrail._contrail over the whole library, and the pure-Python layer of
# python/contrail/. The build tree holds an importable package in
# ${CMAKE_BINARY_DIR}/python (PYTHONPATH=build/python); `cmake --install`
# (component python) and `pip install --no-build-isolation ./python` install it.
set(CONTRAIL_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/contrail)

# NO_EXTRAS: without pybind11's link-time optimisation (it would only reach the
# two binding files, and GCC's LTO wrapper warns on every build) and stripping.
pybind11_add_module(contrail_python MODULE NO_EXTRAS src/module.cpp src/bind_models.cpp)
target_link_libraries(contrail_python PRIVATE contrail::app)
target_compile_definitions(contrail_python PRIVATE CONTRAIL_VERSION="${PROJECT_VERSION}")
set_target_properties(contrail_python PROPERTIES
  OUTPUT_NAME _contrail
  LIBRARY_OUTPUT_DIRECTORY ${CONTRAIL_PYTHON_PACKAGE_DIR})
contrail_warnings(contrail_python)
# The URDF parser module (src/io/urdf_parser.hpp) travels in the package, next
# to the extension, where the library looks for it first.
add_dependencies(contrail_python contrail_urdf_parser)
add_custom_command(TARGET contrail_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different $<TARGET_FILE:contrail_urdf_parser> ${CONTRAIL_PYTHON_PACKAGE_DIR}/)

# The pure-Python files, copied next to the extension (configure_file reruns
# CMake when one changes).
set(CONTRAIL_PYTHON_FILES __init__.py _contrail.pyi py.typed)
foreach(f IN LISTS CONTRAIL_PYTHON_FILES)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/contrail/${f} ${CONTRAIL_PYTHON_PACKAGE_DIR}/${f} COPYONLY)
endforeach()

if(NOT CONTRAIL_PYTHON_INSTALL_DIR)
  set(CONTRAIL_PYTHON_INSTALL_DIR
      ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
endif()
install(TARGETS contrail_python LIBRARY DESTINATION ${CONTRAIL_PYTHON_INSTALL_DIR}/contrail COMPONENT python)
install(TARGETS contrail_urdf_parser LIBRARY DESTINATION ${CONTRAIL_PYTHON_INSTALL_DIR}/contrail COMPONENT python)
foreach(f IN LISTS CONTRAIL_PYTHON_FILES)
  install(FILES contrail/${f} DESTINATION ${CONTRAIL_PYTHON_INSTALL_DIR}/contrail COMPONENT python)
endforeach()
