# The library in four layers, linked one way only (cmake/layers.txt says which
# folder belongs to which; tests/scripts/check_layers.sh keeps the includes so):
#
#   contrail_core       (contrail::core)       models, references, controllers, simulation, analysis
#   contrail_synthesis  (contrail::synthesis)  contraction metrics and conditions (own small SDP solver, DSDP)
#   contrail_studies    (contrail::studies)    run, Monte Carlo, rate, certify, reproduce, tune (NLopt): typed results
#   contrail_app        (contrail::app)        scenarios, registries, writers, figures, expressions
#   contrail_mpi        (contrail::mpi)        the MPI transport of shared studies (studies layer; the CLI links it)
#
# contrail::contrail links all four (the whole library).
file(STRINGS ${PROJECT_SOURCE_DIR}/cmake/layers.txt _contrail_layer_lines)
set(_contrail_layer_paths "")
foreach(line IN LISTS _contrail_layer_lines)
  if(line MATCHES "^([^ \t#]+)[ \t]+(core|synthesis|studies|app)([ \t]|$)")
    list(APPEND _contrail_layer_paths ${CMAKE_MATCH_1})
    set(_contrail_layer_of_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
  elseif(NOT line MATCHES "^[ \t]*(#.*)?$")
    message(FATAL_ERROR "cmake/layers.txt: cannot read the line '${line}' (expected PATH LAYER)")
  endif()
endforeach()
# Sources are grouped by concept (one folder per include/contrail/<concept>).
file(GLOB_RECURSE _contrail_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The offscreen renderer needs MuJoCo, EGL and lodepng: added below when found.
if(NOT CONTRAIL_MUJOCO_RENDER)
  list(FILTER _contrail_sources EXCLUDE REGEX "^engines/mujoco_render\\.cpp$")
endif()
# The loader of MuJoCo (and EGL) at run time, in a build with MuJoCo.
if(NOT CONTRAIL_WITH_MUJOCO)
  list(FILTER _contrail_sources EXCLUDE REGEX "^engines/mujoco_library\\.cpp$")
endif()
# The MPI transport (studies/mpi.cpp) is a library of its own, contrail::mpi,
# linked only by what launches studies (the CLI), and MPI itself is in a module
# (studies/mpi_transport.cpp) that it loads only under an MPI launcher.
list(FILTER _contrail_sources EXCLUDE REGEX "^studies/mpi(_transport)?\\.cpp$")
# The URDF parser (io/urdf_parser.cpp) is a module linked to urdfdom, loaded by
# io/urdf.cpp on the first URDF it reads.
list(FILTER _contrail_sources EXCLUDE REGEX "^io/urdf_parser\\.cpp$")
set(CONTRAIL_CORE_SOURCES "")
set(CONTRAIL_SYNTHESIS_SOURCES "")
set(CONTRAIL_STUDIES_SOURCES "")
set(CONTRAIL_APP_SOURCES "")
foreach(src IN LISTS _contrail_sources)
  string(REGEX REPLACE "\\.[^./]*$" "" _stem ${src})
  set(_layer "")
  set(_best 0)
  foreach(path IN LISTS _contrail_layer_paths)
    string(LENGTH "${path}" _len)
    if((src STREQUAL path OR _stem STREQUAL path OR src MATCHES "^${path}/") AND _len GREATER _best)
      set(_layer ${_contrail_layer_of_${path}})
      set(_best ${_len})
    endif()
  endforeach()
  if(NOT _layer)
    message(FATAL_ERROR "src/${src}: in no layer (add its folder to cmake/layers.txt)")
  endif()
  string(TOUPPER ${_layer} _layer)
  list(APPEND CONTRAIL_${_layer}_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${src})
endforeach()

# The settings every layer shares.
function(contrail_layer target export_name)
  add_library(${target} ${ARGN})
  add_library(contrail::${export_name} ALIAS ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  # sin and cos of one angle fuse into one sincos call only when they cannot set errno.
  target_compile_options(${target} PRIVATE -fno-math-errno)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${export_name})
  contrail_warnings(${target})
endfunction()

# core: Eigen and SUNDIALS CVODE (simulation/simulate.cpp, the cvode_bdf integrator).
contrail_layer(contrail_core core ${CONTRAIL_CORE_SOURCES})
target_link_libraries(contrail_core
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE ${CONTRAIL_SUNDIALS_LINK} ${CMAKE_DL_LIBS})
# Internal headers of src/core/ (core/shared_library.hpp: dlopen of the optional libraries).
target_include_directories(contrail_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# DSDP (semidefinite programming, the synthesis' fallback solver): only its
# header at build time. contraction/dsdp_library.cpp loads the shared library on
# the first DSDP solve (dlopen), so that the processes that never need it (nearly
# all: the built-in solver decides most tests) do not map it and its LAPACK, BLAS
# and gfortran at start. CONTRAIL_DSDP_SONAME is the library's soname
# (libdsdp-5.8gf.so on Debian), CONTRAIL_DSDP_PATH its full path, tried second.
find_library(DSDP_LIBRARY NAMES dsdp REQUIRED)
find_path(DSDP_INCLUDE_DIR dsdp5.h PATH_SUFFIXES dsdp REQUIRED)
if(DSDP_LIBRARY MATCHES "\\.a$")
  message(FATAL_ERROR "DSDP: ${DSDP_LIBRARY} is a static library; the synthesis loads DSDP's shared library (Debian: libdsdp-dev)")
endif()
contrail_loadable(${DSDP_LIBRARY} _contrail_dsdp)
list(GET _contrail_dsdp 0 _contrail_dsdp_soname)
list(GET _contrail_dsdp 1 _contrail_dsdp_path)

# synthesis: the core plus DSDP (loaded at run time).
contrail_layer(contrail_synthesis synthesis ${CONTRAIL_SYNTHESIS_SOURCES})
target_link_libraries(contrail_synthesis PUBLIC contrail_core)
target_include_directories(contrail_synthesis SYSTEM PRIVATE ${DSDP_INCLUDE_DIR})
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/contraction/dsdp_library.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  CONTRAIL_DSDP_SONAME="${_contrail_dsdp_soname}" CONTRAIL_DSDP_PATH="${_contrail_dsdp_path}")
# Internal headers of src/contraction/ (contraction/small_sdp.hpp, our own small SDP solver).
target_include_directories(contrail_synthesis PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# studies: the studies on a plain C++ problem (no file, no text format), with
# NLopt for the gain tuning (studies/tune.cpp), loaded at run time.
contrail_layer(contrail_studies studies ${CONTRAIL_STUDIES_SOURCES})
target_link_libraries(contrail_studies PUBLIC contrail_synthesis contrail_core)
target_include_directories(contrail_studies SYSTEM PRIVATE ${NLOPT_CXX_INCLUDE_DIR})
list(GET _contrail_nlopt 0 _contrail_nlopt_soname)
list(GET _contrail_nlopt 1 _contrail_nlopt_path)
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/studies/nlopt_library.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  CONTRAIL_NLOPT_SONAME="${_contrail_nlopt_soname}" CONTRAIL_NLOPT_PATH="${_contrail_nlopt_path}")
# Internal headers of src/studies/ (studies/workers.hpp).
target_include_directories(contrail_studies PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# mpi: the MPI transport of shared studies (studies/mpi.hpp), with MPI when
# CONTRAIL_WITH_MPI (else the same functions, refusing a launch of several ranks).
contrail_layer(contrail_mpi mpi ${CMAKE_CURRENT_SOURCE_DIR}/studies/mpi.cpp)
target_link_libraries(contrail_mpi PUBLIC contrail_studies)
if(CONTRAIL_WITH_MPI)
  # The module with the MPI calls, loaded (dlopen) by mpi_session() only when an
  # MPI launcher started the process: a plain run maps none of Open MPI's
  # libraries. It sits next to the CLI in the build tree and in
  # <libdir>/contrail/ when installed; studies/mpi.cpp looks in both.
  add_library(contrail_mpi_transport MODULE ${CMAKE_CURRENT_SOURCE_DIR}/studies/mpi_transport.cpp)
  target_include_directories(contrail_mpi_transport PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_compile_features(contrail_mpi_transport PRIVATE cxx_std_20)
  target_link_libraries(contrail_mpi_transport PRIVATE MPI::MPI_C)
  set_target_properties(contrail_mpi_transport PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/apps)
  contrail_warnings(contrail_mpi_transport)
  install(TARGETS contrail_mpi_transport LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/contrail)
  target_include_directories(contrail_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(contrail_mpi contrail_mpi_transport)
  target_compile_definitions(contrail_mpi PRIVATE CONTRAIL_WITH_MPI=1
    CONTRAIL_MPI_TRANSPORT_FILE="libcontrail_mpi_transport.so"
    CONTRAIL_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
    CONTRAIL_MPI_TRANSPORT_INSTALLED="${CMAKE_INSTALL_FULL_LIBDIR}/contrail/libcontrail_mpi_transport.so"
    CONTRAIL_MPI_TRANSPORT_BUILT="$<TARGET_FILE:contrail_mpi_transport>")
endif()

# app: everything that touches text and files (scenarios and their registries,
# writers, figures, expressions), with its parsers and formats private. src/ holds its internal
# headers (io/config_reader.hpp: yaml-cpp), which are not installed.
contrail_layer(contrail_app app ${CONTRAIL_APP_SOURCES})
target_include_directories(contrail_app PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(contrail_app
  PUBLIC contrail_studies contrail_synthesis contrail_core
  PRIVATE ${CONTRAIL_YAML_CPP_LINK} nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# URDF robots: urdfdom's headers here (io/urdf.cpp reads its model), the
# library in the module io/urdf.cpp loads (dlopen) on the first URDF, so that a
# command without a robot does not map urdfdom, TinyXML and console_bridge at
# start. The module sits next to the CLI in the build tree and in
# <libdir>/contrail/ when installed (core/shared_library.hpp, module_entry_point).
target_include_directories(contrail_app SYSTEM PRIVATE $<TARGET_PROPERTY:PkgConfig::URDFDOM,INTERFACE_INCLUDE_DIRECTORIES>)
add_library(contrail_urdf_parser MODULE ${CMAKE_CURRENT_SOURCE_DIR}/io/urdf_parser.cpp)
target_include_directories(contrail_urdf_parser PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(contrail_urdf_parser PRIVATE cxx_std_20)
target_link_libraries(contrail_urdf_parser PRIVATE PkgConfig::URDFDOM)
set_target_properties(contrail_urdf_parser PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/apps
                                                      CXX_VISIBILITY_PRESET hidden)
contrail_warnings(contrail_urdf_parser)
install(TARGETS contrail_urdf_parser LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/contrail)
add_dependencies(contrail_app contrail_urdf_parser)
target_compile_definitions(contrail_app PRIVATE
  CONTRAIL_URDF_PARSER_FILE="libcontrail_urdf_parser.so"
  CONTRAIL_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
  CONTRAIL_URDF_PARSER_INSTALLED="${CMAKE_INSTALL_FULL_LIBDIR}/contrail/libcontrail_urdf_parser.so"
  CONTRAIL_URDF_PARSER_BUILT="$<TARGET_FILE:contrail_urdf_parser>")
# MuJoCo (optional, engines/mujoco.cpp): without it the engine reports that it is missing.
# Its headers only at build time: engines/mujoco_library.cpp loads the library
# (and EGL, for frames) when first used, so that a command that needs neither
# does not map them at start. lodepng (PNG frames) too: it brings libstdc++'s
# shared library.
set(_contrail_mujoco_sources ${CMAKE_CURRENT_SOURCE_DIR}/engines/mujoco.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/engines/mujoco_library.cpp ${CMAKE_CURRENT_SOURCE_DIR}/engines/mujoco_render.cpp)
if(CONTRAIL_WITH_MUJOCO)
  target_include_directories(contrail_app SYSTEM PRIVATE $<TARGET_PROPERTY:contrail::mujoco,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(contrail_app PRIVATE ${CMAKE_DL_LIBS})
  contrail_loadable(${MUJOCO_LIBRARY} _contrail_mujoco)
  list(GET _contrail_mujoco 0 _contrail_mujoco_soname)
  list(GET _contrail_mujoco 1 _contrail_mujoco_path)
  set_property(SOURCE ${_contrail_mujoco_sources} APPEND PROPERTY COMPILE_DEFINITIONS CONTRAIL_WITH_MUJOCO=1
               CONTRAIL_MUJOCO_SONAME="${_contrail_mujoco_soname}" CONTRAIL_MUJOCO_PATH="${_contrail_mujoco_path}")
endif()
if(CONTRAIL_MUJOCO_RENDER)
  target_include_directories(contrail_app SYSTEM PRIVATE $<TARGET_PROPERTY:contrail::egl,INTERFACE_INCLUDE_DIRECTORIES>)
  target_include_directories(contrail_app SYSTEM PRIVATE $<TARGET_PROPERTY:contrail::lodepng,INTERFACE_INCLUDE_DIRECTORIES>)
  contrail_loadable(${EGL_LIBRARY} _contrail_egl)
  list(GET _contrail_egl 0 _contrail_egl_soname)
  list(GET _contrail_egl 1 _contrail_egl_path)
  contrail_loadable(${LODEPNG_LIBRARY} _contrail_lodepng)
  list(GET _contrail_lodepng 0 _contrail_lodepng_soname)
  list(GET _contrail_lodepng 1 _contrail_lodepng_path)
  set_property(SOURCE ${_contrail_mujoco_sources} APPEND PROPERTY COMPILE_DEFINITIONS CONTRAIL_MUJOCO_RENDER=1
               CONTRAIL_EGL_SONAME="${_contrail_egl_soname}" CONTRAIL_EGL_PATH="${_contrail_egl_path}"
               CONTRAIL_LODEPNG_SONAME="${_contrail_lodepng_soname}" CONTRAIL_LODEPNG_PATH="${_contrail_lodepng_path}")
endif()

# The built-in default scenario (contrail scenario print/run without a file) is
# examples/paper_cart_pendulum.yaml, embedded at build time so the two never drift.
set(_contrail_default_scenario ${PROJECT_SOURCE_DIR}/examples/paper_cart_pendulum.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_contrail_default_scenario})
file(READ ${_contrail_default_scenario} CONTRAIL_DEFAULT_SCENARIO_YAML)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/io/default_scenario.cpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scenario.cpp @ONLY)
target_sources(contrail_app PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scenario.cpp)

# contrail::contrail: the whole library (all four layers).
add_library(contrail INTERFACE)
add_library(contrail::contrail ALIAS contrail)
target_link_libraries(contrail INTERFACE contrail_core contrail_synthesis contrail_studies contrail_app)

set(CONTRAIL_LIBRARY_TARGETS contrail_core contrail_synthesis contrail_studies contrail_app contrail_mpi PARENT_SCOPE)
# One export set per layer, so that find_package(contrail COMPONENTS core) loads
# (and finds the dependencies of) the core only: cmake/contrailConfig.cmake.in.
foreach(_t IN ITEMS core synthesis studies app mpi)
  string(SUBSTRING ${_t} 0 1 _first)
  string(TOUPPER ${_first} _first)
  string(SUBSTRING ${_t} 1 -1 _rest)
  install(TARGETS contrail_${_t} EXPORT contrail${_first}${_rest}Targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endforeach()
install(TARGETS contrail EXPORT contrailTargets)
