# Stand-alone consumer of an installed contrail (proves the exported package):
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<install prefix>
# Inside the main build it is built against the in-tree target instead.
cmake_minimum_required(VERSION 3.20)
project(contrail_examples LANGUAGES CXX)
if(NOT TARGET contrail::studies)
  find_package(contrail REQUIRED COMPONENTS core studies)  # Eigen, SUNDIALS and DSDP: no YAML, no JSON
endif()
# Each example links the one layer it uses.
add_executable(track_paper track_paper.cpp)
target_link_libraries(track_paper PRIVATE contrail::core)  # the core layer only: Eigen and SUNDIALS
add_executable(montecarlo_in_code montecarlo_in_code.cpp)
target_link_libraries(montecarlo_in_code PRIVATE contrail::studies)  # studies, synthesis, core
foreach(_example IN ITEMS track_paper montecarlo_in_code)
  target_compile_features(${_example} PRIVATE cxx_std_20)
  if(COMMAND contrail_warnings)  # inside the main build: the project's warning flags
    contrail_warnings(${_example})
  endif()
endforeach()
