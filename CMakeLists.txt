cmake_minimum_required(VERSION 3.20)
project(contrail VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CONTRAIL_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(CONTRAIL_TOP_LEVEL ON)
endif()

option(CONTRAIL_BUILD_TESTS "Build the GoogleTest suite" ${CONTRAIL_TOP_LEVEL})
option(CONTRAIL_BUILD_BENCHMARKS "Build the Google Benchmark targets" ${CONTRAIL_TOP_LEVEL})
option(CONTRAIL_BUILD_APPS "Build the contrail command-line tool" ON)
option(CONTRAIL_BUILD_EXAMPLES "Build the C++ examples" ${CONTRAIL_TOP_LEVEL})
option(CONTRAIL_WERROR "Treat warnings as errors" OFF)
option(CONTRAIL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CONTRAIL_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see scripts/fuzz.sh)" OFF)
# The Python package (python/, docs/python.md): on by default when the Python
# headers and pybind11 are found (not with the sanitizers or the fuzz build:
# an instrumented extension needs an instrumented interpreter). The
# interpreter is Debian's /usr/bin/python3 when present (its numpy and pytest
# come from scripts/packages.txt); -DPython3_EXECUTABLE=... picks another.
set(_contrail_python_default OFF)
if(NOT CONTRAIL_SANITIZE AND NOT CONTRAIL_FUZZ)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 3.8 QUIET COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(_contrail_python_default ON)
  endif()
endif()
option(CONTRAIL_BUILD_PYTHON "Build the Python package (pybind11; python/)" ${_contrail_python_default})

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# contrail_loadable(LIBRARY VAR): for a shared library found by find_library,
# sets VAR to the list "soname;full path" that contrail's loader (src/core/
# shared_library.hpp) tries in turn when it loads the library at run time
# (dlopen: DSDP, MuJoCo, EGL are loaded when first used, not at start). The
# soname is read with objdump when it is there, else the real file's name.
function(contrail_loadable library var)
  file(REAL_PATH ${library} _path)
  get_filename_component(_name ${_path} NAME)
  find_program(CONTRAIL_OBJDUMP objdump)
  if(CONTRAIL_OBJDUMP)
    execute_process(COMMAND ${CONTRAIL_OBJDUMP} -p ${_path} OUTPUT_VARIABLE _out ERROR_QUIET)
    if(_out MATCHES "SONAME[ \t]+([^ \t\r\n]+)")
      set(_name ${CMAKE_MATCH_1})
    endif()
  endif()
  set(${var} "${_name};${_path}" PARENT_SCOPE)
endfunction()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
# muParser: not a dependency of the library (expressions have their own parser,
# src/expr/expression.cpp); the tests compare that parser's values with
# muParser's on random expressions (tests/io/test_expression.cpp), and
# bench/bench_expression.cpp times the two.
if(CONTRAIL_BUILD_TESTS OR CONTRAIL_BUILD_BENCHMARKS)
  pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)
endif()
# URDF robots (io/urdf.cpp): urdfdom, with the TinyXML it parses with (also used
# for line numbers) and console_bridge (its messages).
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom tinyxml console_bridge)
find_package(Threads REQUIRED)
find_package(SUNDIALS 6 REQUIRED CONFIG)  # CVODE, the stiff (BDF) integrator
# SUNDIALS and yaml-cpp linked from their static archives (Debian ships both):
# every program that links the library (the CLI, each test) then maps two
# shared libraries fewer at start (SUNDIALS' four become none, yaml-cpp's one).
# On this project's VM each costs about 0.4 ms per start (mapping, page faults,
# relocations): `contrail run --no-figures` 3.6 % faster, `contrail --help`
# 11 % (bench/RESULTS.md, session 20). OFF, or no archive: the shared ones.
set(_contrail_sundials_parts cvode nvecserial sunmatrixdense sunlinsoldense)
find_library(CONTRAIL_YAML_CPP_ARCHIVE NAMES libyaml-cpp.a)
set(_contrail_static_default OFF)
if(CONTRAIL_YAML_CPP_ARCHIVE)
  set(_contrail_static_default ON)
  foreach(_part IN LISTS _contrail_sundials_parts)
    if(NOT TARGET SUNDIALS::${_part}_static)
      set(_contrail_static_default OFF)
    endif()
  endforeach()
endif()
option(CONTRAIL_STATIC_DEPENDENCIES "Link SUNDIALS and yaml-cpp from their static archives" ${_contrail_static_default})
if(CONTRAIL_STATIC_DEPENDENCIES)
  if(NOT _contrail_static_default)
    message(FATAL_ERROR "CONTRAIL_STATIC_DEPENDENCIES: libyaml-cpp.a or SUNDIALS' static targets not found "
                        "(libyaml-cpp-dev, libsundials-dev); configure with -DCONTRAIL_STATIC_DEPENDENCIES=OFF")
  endif()
  set(_contrail_sundials_kind static)
  add_library(contrail::yaml-cpp-static STATIC IMPORTED GLOBAL)
  set_target_properties(contrail::yaml-cpp-static PROPERTIES IMPORTED_LOCATION ${CONTRAIL_YAML_CPP_ARCHIVE}
    INTERFACE_INCLUDE_DIRECTORIES "$<TARGET_PROPERTY:yaml-cpp,INTERFACE_INCLUDE_DIRECTORIES>")
  # Debian's libyaml-cpp.a is built for executables only (position-independent
  # executable code, not PIC): a shared object that links contrail (the Python
  # extension) takes the shared library. The expression is evaluated on the
  # target that links, here and in the exported package.
  set(CONTRAIL_YAML_CPP_LINK
      "$<IF:$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>,contrail::yaml-cpp-static,yaml-cpp>")
  message(STATUS "SUNDIALS, yaml-cpp: static (${CONTRAIL_YAML_CPP_ARCHIVE})")
else()
  set(_contrail_sundials_kind shared)
  set(CONTRAIL_YAML_CPP_LINK yaml-cpp)
  message(STATUS "SUNDIALS, yaml-cpp: shared")
endif()
list(TRANSFORM _contrail_sundials_parts PREPEND SUNDIALS:: OUTPUT_VARIABLE CONTRAIL_SUNDIALS_LINK)
# The C++ runtime linked into the CLI (-static-libstdc++ -static-libgcc, GCC):
# once expressions had their own parser (muParser gone), libstdc++ was the
# CLI's largest shared library at start, about 1.3 ms of every command on this
# project's VM (bench/RESULTS.md, session 21). The CLI then maps libc and libm
# only; a module it loads when needed (the URDF parser, MuJoCo, the MPI
# transport) brings the shared libstdc++ with it, which is sound across their
# interfaces: plain data and C calls, exceptions caught on their own side.
# Libraries, tests and the Python extension keep the shared runtime.
set(_contrail_static_runtime_default OFF)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.a OUTPUT_VARIABLE _contrail_libstdcxx_a
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(IS_ABSOLUTE "${_contrail_libstdcxx_a}" AND EXISTS "${_contrail_libstdcxx_a}")
    set(_contrail_static_runtime_default ON)
  endif()
endif()
option(CONTRAIL_STATIC_RUNTIME "Link libstdc++ and libgcc into the contrail CLI statically (GCC)"
       ${_contrail_static_runtime_default})
if(CONTRAIL_STATIC_RUNTIME AND NOT _contrail_static_runtime_default)
  message(FATAL_ERROR "CONTRAIL_STATIC_RUNTIME: needs GCC and its libstdc++.a (g++); configure with -DCONTRAIL_STATIC_RUNTIME=OFF")
endif()
list(TRANSFORM CONTRAIL_SUNDIALS_LINK APPEND _${_contrail_sundials_kind})
# NLopt's derivative-free optimisers (studies/tune.cpp, `contrail tune`), the
# C++ build (libnlopt-cxx-dev: nlopt.h, libnlopt_cxx). Found directly: its
# CMake package shares the name NLopt with the C build's (libnlopt-dev, which
# find_package prefers). Not linked: the tuner loads it when it first runs
# (src/studies/nlopt_library.hpp), so that no other command maps it at start.
find_path(NLOPT_CXX_INCLUDE_DIR nlopt.hpp REQUIRED)
find_library(NLOPT_CXX_LIBRARY nlopt_cxx REQUIRED)
if(NLOPT_CXX_LIBRARY MATCHES "\\.a$")
  message(FATAL_ERROR "NLopt: ${NLOPT_CXX_LIBRARY} is a static library; the tuner loads NLopt's shared library (Debian: libnlopt-cxx-dev)")
endif()
contrail_loadable(${NLOPT_CXX_LIBRARY} _contrail_nlopt)

# MuJoCo (libmujoco-dev), optional: the true plant integrated by MuJoCo
# (plant.engine: mujoco, src/engines/mujoco.cpp) and the cross-checks of
# tests/models/test_mujoco.cpp and tests/engines/. On by default when found.
# Found directly: Debian 12's mujocoConfig.cmake cannot be used (its target
# names /usr/include/libqhull_r/, which no dependency of libmujoco-dev
# installs, and it requires OpenGL).
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY AND NOT CONTRAIL_FUZZ)
  set(_contrail_mujoco_default ON)
else()
  set(_contrail_mujoco_default OFF)
endif()
option(CONTRAIL_WITH_MUJOCO "MuJoCo as a true plant (libmujoco-dev)" ${_contrail_mujoco_default})
if(CONTRAIL_WITH_MUJOCO)
  if(NOT MUJOCO_INCLUDE_DIR OR NOT MUJOCO_LIBRARY)
    message(FATAL_ERROR "CONTRAIL_WITH_MUJOCO: mujoco/mujoco.h or libmujoco not found (libmujoco-dev)")
  endif()
  add_library(contrail::mujoco UNKNOWN IMPORTED GLOBAL)
  set_target_properties(contrail::mujoco PROPERTIES IMPORTED_LOCATION ${MUJOCO_LIBRARY}
                                                    INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})
  message(STATUS "MuJoCo: ${MUJOCO_LIBRARY} (plant.engine: mujoco)")
  # Offscreen frames (src/engines/mujoco_render.cpp, contrail run --frames):
  # EGL (libegl-dev) on Mesa's surfaceless platform with llvmpipe
  # (libgl1-mesa-dri), PNG by lodepng (liblodepng-dev).
  find_library(EGL_LIBRARY EGL)
  find_path(EGL_INCLUDE_DIR EGL/egl.h)
  find_library(LODEPNG_LIBRARY lodepng)
  find_path(LODEPNG_INCLUDE_DIR lodepng.h)
  if(EGL_LIBRARY AND EGL_INCLUDE_DIR AND LODEPNG_LIBRARY AND LODEPNG_INCLUDE_DIR)
    set(CONTRAIL_MUJOCO_RENDER ON)
    add_library(contrail::egl UNKNOWN IMPORTED GLOBAL)
    set_target_properties(contrail::egl PROPERTIES IMPORTED_LOCATION ${EGL_LIBRARY}
                                                   INTERFACE_INCLUDE_DIRECTORIES ${EGL_INCLUDE_DIR})
    add_library(contrail::lodepng UNKNOWN IMPORTED GLOBAL)
    set_target_properties(contrail::lodepng PROPERTIES IMPORTED_LOCATION ${LODEPNG_LIBRARY}
                                                       INTERFACE_INCLUDE_DIRECTORIES ${LODEPNG_INCLUDE_DIR})
  else()
    set(CONTRAIL_MUJOCO_RENDER OFF)
    message(STATUS "MuJoCo offscreen frames: off (libegl-dev or liblodepng-dev not found)")
  endif()
else()
  set(CONTRAIL_MUJOCO_RENDER OFF)
  message(STATUS "MuJoCo: off (libmujoco-dev not found): plant.engine: mujoco reports that it is missing")
endif()

# MPI (Open MPI: libopenmpi-dev, openmpi-bin), optional: `mpirun -n N contrail
# montecarlo|sweep` shares a study among N ranks (studies/mpi.hpp). On by
# default when found; only the CLI links it (contrail::mpi).
# The C API (MPI::MPI_C: FindMPI needs the C language for it), not the
# deprecated MPI-2 C++ bindings.
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(MPI COMPONENTS C QUIET)
endif()
option(CONTRAIL_WITH_MPI "Studies shared among MPI ranks (libopenmpi-dev)" ${MPI_C_FOUND})
if(CONTRAIL_WITH_MPI)
  if(NOT MPI_C_FOUND)
    message(FATAL_ERROR "CONTRAIL_WITH_MPI: no MPI found (libopenmpi-dev)")
  endif()
  message(STATUS "MPI: ${MPI_C_LIBRARIES} (mpirun -n N contrail montecarlo|sweep)")
  find_program(CONTRAIL_MPIEXEC NAMES mpirun mpiexec HINTS ${MPIEXEC_EXECUTABLE})
else()
  message(STATUS "MPI: off (libopenmpi-dev not found): studies use the threads of one process")
endif()

# The project's warning flags, for every target it builds (library, CLI, tests,
# benchmarks, examples, fuzz target). CONTRAIL_WERROR=ON (CI) makes them errors.
function(contrail_warnings target)
  if(NOT CONTRAIL_TOP_LEVEL)
    return()
  endif()
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(CONTRAIL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(CONTRAIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src)
if(CONTRAIL_FUZZ)
  add_subdirectory(fuzz)
endif()
if(CONTRAIL_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(CONTRAIL_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    find_package(Python3 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG REQUIRED)
  endif()
  add_subdirectory(python)
endif()
if(CONTRAIL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CONTRAIL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CONTRAIL_BUILD_EXAMPLES)
  add_subdirectory(examples/cpp)
endif()

# Package export: find_package(contrail [COMPONENTS core synthesis studies app mpi contrail])
# gives contrail::core, contrail::synthesis, contrail::studies, contrail::app,
# contrail::mpi and contrail::contrail
# (all of them without COMPONENTS). Internal headers live under src/ and are not installed.
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(_set IN ITEMS contrailCoreTargets contrailSynthesisTargets contrailStudiesTargets contrailAppTargets
                      contrailMpiTargets contrailTargets)
  install(EXPORT ${_set} NAMESPACE contrail:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/contrail)
endforeach()
configure_package_config_file(cmake/contrailConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/contrailConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/contrail)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/contrailConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/contrailConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/contrailConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/contrail)
