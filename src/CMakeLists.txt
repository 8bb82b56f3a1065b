# Sources are grouped by concept (one folder per include/contrail/<concept>).
file(GLOB_RECURSE CONTRAIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(contrail ${CONTRAIL_SOURCES})
add_library(contrail::contrail ALIAS contrail)
target_include_directories(contrail PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(contrail
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json PkgConfig::MUPARSER)
target_compile_features(contrail PUBLIC cxx_std_20)
# sin and cos of one angle fuse into one sincos call only when they cannot set errno.
target_compile_options(contrail PRIVATE -fno-math-errno)
set_target_properties(contrail PROPERTIES POSITION_INDEPENDENT_CODE ON)
contrail_warnings(contrail)
install(TARGETS contrail EXPORT contrailTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# DSDP (semidefinite programming, used by contraction/synthesis.cpp). An
# imported target so that the exported contrail (a static library) carries
# $<LINK_ONLY:contrail::dsdp>; contrailConfig.cmake recreates the target.
find_library(DSDP_LIBRARY NAMES dsdp REQUIRED)
find_path(DSDP_INCLUDE_DIR dsdp5.h PATH_SUFFIXES dsdp REQUIRED)
if(NOT TARGET contrail::dsdp)
  add_library(contrail::dsdp UNKNOWN IMPORTED GLOBAL)
  set_target_properties(contrail::dsdp PROPERTIES
    IMPORTED_LOCATION ${DSDP_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${DSDP_INCLUDE_DIR})
  if(DSDP_LIBRARY MATCHES "\\.a$")  # a static DSDP needs LAPACK/BLAS explicitly
    find_package(LAPACK REQUIRED)
    set_property(TARGET contrail::dsdp PROPERTY INTERFACE_LINK_LIBRARIES ${LAPACK_LIBRARIES})
  endif()
endif()
target_link_libraries(contrail PRIVATE contrail::dsdp)

# The built-in default scenario (contrail scenario print/run without a file) is
# examples/paper_cart_pendulum.yaml, embedded at build time so the two never drift.
set(_contrail_default_scenario ${PROJECT_SOURCE_DIR}/examples/paper_cart_pendulum.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_contrail_default_scenario})
file(READ ${_contrail_default_scenario} CONTRAIL_DEFAULT_SCENARIO_YAML)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/io/default_scenario.cpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scenario.cpp @ONLY)
target_sources(contrail PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scenario.cpp)

# SUNDIALS CVODE (simulation/simulate.cpp, the cvode_bdf integrator).
target_link_libraries(contrail PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
