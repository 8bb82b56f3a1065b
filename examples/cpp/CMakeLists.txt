# Stand-alone consumer of an installed contrail (proves the exported package):
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<install prefix>
# Inside the main build it is built against the in-tree target instead.
cmake_minimum_required(VERSION 3.20)
project(contrail_examples LANGUAGES CXX)
if(NOT TARGET contrail::core)
  find_package(contrail REQUIRED COMPONENTS core)  # Eigen and SUNDIALS only
endif()
add_executable(track_paper track_paper.cpp)
target_link_libraries(track_paper PRIVATE contrail::core)  # the core layer only: Eigen and SUNDIALS
target_compile_features(track_paper PRIVATE cxx_std_20)
if(COMMAND contrail_warnings)  # inside the main build: the project's warning flags
  contrail_warnings(track_paper)
endif()
