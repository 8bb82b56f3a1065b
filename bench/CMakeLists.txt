find_package(benchmark REQUIRED)
file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS _bench_srcs)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE contrail::contrail benchmark::benchmark)
  contrail_warnings(${name})
endforeach()

# bench_synthesis times the internal 4 x 4 eigenvalue solver (src/core/sym4_eigen.hpp).
target_include_directories(bench_synthesis PRIVATE ${PROJECT_SOURCE_DIR}/src)

# bench_robot compares with Orocos KDL on the same URDF files (robots/).
find_package(orocos_kdl REQUIRED CONFIG)
find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)
find_library(TINYXML2_LIBRARY tinyxml2 REQUIRED)
target_compile_definitions(bench_robot PRIVATE CONTRAIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(bench_robot PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(bench_robot PRIVATE ${KDL_PARSER_LIBRARY} ${orocos_kdl_LIBRARIES} ${TINYXML2_LIBRARY})

# bench_expression compares the expression evaluator with muParser's.
target_link_libraries(bench_expression PRIVATE PkgConfig::MUPARSER)
