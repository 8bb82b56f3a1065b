find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per library concept (tests/<concept>/*.cpp), so a failure
# names its area and the suite builds in parallel.
function(contrail_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE contrail::contrail GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  contrail_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(area IN ITEMS core models references controllers simulation analysis io contraction cli plot)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(CONTRAIL_SANITIZE)
    # The allocation-counting test replaces malloc/free and operator new,
    # which AddressSanitizer owns in a sanitized build: it runs in the normal build only.
    list(FILTER _srcs EXCLUDE REGEX "test_allocations\\.cpp$")
  endif()
  # The MuJoCo cross-check is an executable of its own (optional, below).
  list(FILTER _srcs EXCLUDE REGEX "/models/test_mujoco\\.cpp$")
  if(_srcs)
    contrail_add_test(test_${area} ${_srcs})
  endif()
endforeach()

# The studies layer's tests link it alone (no app layer: no YAML, no files),
# which proves that a program can run the studies on a Problem built in C++.
file(GLOB _studies_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/studies/*.cpp)
add_executable(test_studies ${_studies_srcs})
target_link_libraries(test_studies PRIVATE contrail::studies GTest::gtest GTest::gtest_main)
# (and src/ for the studies' internal item pool, studies/items.hpp, in test_distributed.cpp)
target_include_directories(test_studies PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
contrail_warnings(test_studies)
gtest_discover_tests(test_studies DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The core tests include the internal 4 x 4 eigenvalue solver (src/core/sym4_eigen.hpp).
if(TARGET test_core)
  target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/src)
endif()

# The contraction tests include the synthesis' internal SDP solver (src/contraction/small_sdp.hpp).
if(TARGET test_contraction)
  target_include_directories(test_contraction PRIVATE ${PROJECT_SOURCE_DIR}/src)
endif()

# io and cli tests: the source tree (example scenarios) and the built CLI.
if(TARGET test_io)
  target_compile_definitions(test_io PRIVATE CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The controller-registry test uses src/io/config_reader.hpp (internal: yaml-cpp).
  target_include_directories(test_io PRIVATE ${PROJECT_SOURCE_DIR}/src)
  # muParser: the independent evaluator that test_expression.cpp compares the expression parser's values with.
  target_link_libraries(test_io PRIVATE ${CONTRAIL_YAML_CPP_LINK} PkgConfig::MUPARSER)
endif()
if(TARGET test_models)
  # The robots in robots/ (the property battery and the KDL cross-check run on each).
  target_compile_definitions(test_models PRIVATE CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Orocos KDL and its URDF parser: the independent check of the dynamics
  # (test_urdf_kdl.cpp). Required, so that the check cannot silently vanish.
  find_package(orocos_kdl REQUIRED CONFIG)
  find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)
  find_library(TINYXML2_LIBRARY tinyxml2 REQUIRED)
  target_include_directories(test_models PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(test_models PRIVATE ${KDL_PARSER_LIBRARY} ${orocos_kdl_LIBRARIES} ${TINYXML2_LIBRARY}
                                            PkgConfig::URDFDOM)
endif()
# MuJoCo (libmujoco-dev, CONTRAIL_WITH_MUJOCO): a second independent check of
# the dynamics, N(q) and h(q, qd) against mj_fullM and qfrc_bias
# (tests/models/test_mujoco.cpp), and MuJoCo as the true plant
# (tests/engines/test_mujoco_plant.cpp). Optional: without MuJoCo the suite
# builds and test_mujoco is skipped.
if(CONTRAIL_WITH_MUJOCO)
  contrail_add_test(test_mujoco ${CMAKE_CURRENT_SOURCE_DIR}/models/test_mujoco.cpp
                                ${CMAKE_CURRENT_SOURCE_DIR}/engines/test_mujoco_plant.cpp)
  target_compile_definitions(test_mujoco PRIVATE CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(test_mujoco PRIVATE contrail::mujoco)
  if(CONTRAIL_MUJOCO_RENDER)
    # The offscreen renderer (src/engines/mujoco_render.hpp: internal).
    contrail_add_test(test_mujoco_render ${CMAKE_CURRENT_SOURCE_DIR}/engines/test_mujoco_render.cpp)
    target_include_directories(test_mujoco_render PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(test_mujoco_render PRIVATE contrail::mujoco contrail::lodepng)
  endif()
else()
  message(STATUS "MuJoCo not found (libmujoco-dev, scripts/packages.txt): test_mujoco, "
                 "the MuJoCo cross-checks, is skipped")
endif()
if(TARGET test_controllers)
  target_compile_definitions(test_controllers PRIVATE CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET test_contraction)
  target_compile_definitions(test_contraction PRIVATE CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET contrail_cli AND TARGET test_cli)
  target_compile_definitions(test_cli PRIVATE CONTRAIL_CLI="$<TARGET_FILE:contrail_cli>"
    CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_cli contrail_cli)
  # The MuJoCo plant's command-line checks (tests/cli/test_mujoco_cli.cpp), when built with it.
  if(CONTRAIL_WITH_MUJOCO)
    target_compile_definitions(test_cli PRIVATE CONTRAIL_WITH_MUJOCO=1)
  endif()
  if(CONTRAIL_MUJOCO_RENDER)
    target_compile_definitions(test_cli PRIVATE CONTRAIL_MUJOCO_RENDER=1)
  endif()
  # The MPI checks (tests/cli/test_mpi_cli.cpp: mpirun -n 3), when built with MPI.
  if(CONTRAIL_WITH_MPI AND CONTRAIL_MPIEXEC)
    target_compile_definitions(test_cli PRIVATE CONTRAIL_MPIEXEC="${CONTRAIL_MPIEXEC}")
  endif()
endif()

# The installed package works downstream (find_package(contrail)).
add_test(NAME Package.FindPackageDownstream
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_test -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
set_tests_properties(Package.FindPackageDownstream PROPERTIES TIMEOUT 600)

# The layers (cmake/layers.txt) are linked one way only: no header or source of a
# lower layer includes a higher one, nor (core, synthesis) an app-layer dependency,
# nor (core) <filesystem>/<fstream>. The second test proves the check fails.
add_test(NAME Layers.NoLowerLayerIncludesAHigherOne COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers.sh)
add_test(NAME Layers.CheckFailsOnABadInclude COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers_test.sh)
set_tests_properties(Layers.NoLowerLayerIncludesAHigherOne Layers.CheckFailsOnABadInclude PROPERTIES TIMEOUT 120)

# scripts/packages.txt stays complete: scripts/check-deps.sh passes on it and
# fails on a copy without libsundials-dev (configures scratch builds: ~20 s).
add_test(NAME Deps.CheckDepsNamesMissingPackage COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_deps_test.sh)
set_tests_properties(Deps.CheckDepsNamesMissingPackage PROPERTIES TIMEOUT 300)

# robots/: every URDF file is a well-formed serial chain with valid inertias, and
# the generated 30-joint chain is what its generator writes.
add_test(NAME Robots.DescriptionsAreValidSerialChains COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/check_urdf.py)
add_test(NAME Robots.GeneratedChainIsUpToDate COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/generate_chain.py --check)
set_tests_properties(Robots.DescriptionsAreValidSerialChains Robots.GeneratedChainIsUpToDate PROPERTIES TIMEOUT 120)

# The Python package's tests (pytest, tests/python/), one ctest entry per file so
# that ctest -j runs them side by side; with the package of the build tree.
if(CONTRAIL_BUILD_PYTHON AND TARGET contrail_python AND TARGET contrail_cli)
  file(GLOB _contrail_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(_test IN LISTS _contrail_python_tests)
    get_filename_component(_name ${_test} NAME_WE)
    add_test(NAME python.${_name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_test}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python.${_name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CONTRAIL_CLI=$<TARGET_FILE:contrail_cli>;CONTRAIL_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1"
      TIMEOUT 600)
  endforeach()
endif()
