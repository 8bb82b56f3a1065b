# Installs the built tree into a scratch prefix, then configures, builds and
# runs examples/cpp against it with find_package(contrail COMPONENTS core studies)
# (track_paper links contrail::core alone, montecarlo_in_code contrail::studies), then a project with find_package(contrail) linking
# contrail::contrail: proves the exported package works downstream.
# Variables: BUILD_DIR, SOURCE_DIR, WORK_DIR.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/cpp -B ${WORK_DIR}/build -G Ninja
                        -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the downstream example failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the downstream example failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/track_paper RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "ok after")
  message(FATAL_ERROR "the downstream example did not run: ${rc}\n${out}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/montecarlo_in_code RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "200 of 200 samples ok")
  message(FATAL_ERROR "the downstream studies example did not run: ${rc}\n${out}")
endif()

# The whole library: find_package(contrail) without components gives every
# layer; contrail::contrail links them (and their link-only dependencies).
file(WRITE ${WORK_DIR}/full/CMakeLists.txt [=[
cmake_minimum_required(VERSION 3.20)
project(contrail_full LANGUAGES CXX)
find_package(contrail REQUIRED)
foreach(t IN ITEMS contrail::core contrail::synthesis contrail::studies contrail::app contrail::contrail)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "find_package(contrail) does not give ${t}")
  endif()
endforeach()
add_executable(full full.cpp)
target_link_libraries(full PRIVATE contrail::contrail)
target_compile_features(full PRIVATE cxx_std_20)
]=])
file(WRITE ${WORK_DIR}/full/full.cpp [=[
#include <contrail/contrail.hpp>
#include <cstdio>
int main() {
  const contrail::Scenario s = contrail::load_scenario_string(contrail::default_scenario_yaml(), "default", {});
  std::printf("loaded %s\n", s.name.c_str());
  return 0;
}
]=])
execute_process(COMMAND ${CMAKE_COMMAND} -S ${WORK_DIR}/full -B ${WORK_DIR}/full/build -G Ninja
                        -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the downstream contrail::contrail project failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/full/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the downstream contrail::contrail project failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/full/build/full RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "loaded paper_cart_pendulum")
  message(FATAL_ERROR "the downstream contrail::contrail project did not run: ${rc}\n${out}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
