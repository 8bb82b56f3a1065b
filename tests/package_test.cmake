# Installs the built tree into a scratch prefix, then configures, builds and
# runs examples/cpp against it with find_package(contrail COMPONENTS core studies)
# (track_paper links contrail::core alone, montecarlo_in_code contrail::studies),
# then a project with find_package(contrail) linking contrail::contrail that also
# registers a controller type of its own through the installed
# contrail/io/registry.hpp and loads a scenario using it: proves the exported
# package works downstream.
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
foreach(t IN ITEMS contrail::core contrail::synthesis contrail::studies contrail::app contrail::mpi contrail::contrail)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "find_package(contrail) does not give ${t}")
  endif()
endforeach()
add_executable(full full.cpp)
target_link_libraries(full PRIVATE contrail::contrail contrail::mpi)
target_compile_features(full PRIVATE cxx_std_20)
]=])
file(WRITE ${WORK_DIR}/full/full.cpp [=[
#include <contrail/contrail.hpp>
#include <contrail/io/registry.hpp>
#include <contrail/studies/mpi.hpp>
#include <cstdio>
int main() {
  const contrail::Scenario s = contrail::load_scenario_string(contrail::default_scenario_yaml(), "default", {});
  std::printf("loaded %s\n", s.name.c_str());
  // The MPI transport links (and, outside a launcher, starts nothing).
  if (contrail::launched_by_mpi()) return 1;
  // A controller type of this project: computed torque with Kp = k I, Kd = I.
  contrail::register_controller_type(
      {"downstream_pd", "computed torque with one gain (a downstream project's type)", {"k"},
       [](const contrail::ConfigNode& node,
          const contrail::ControllerBuildContext& ctx) -> std::shared_ptr<const contrail::Controller> {
         const int n = ctx.nominal->dof();
         const double k = node.number_or("k", 10.0);
         if (!(k > 0)) node.child("k").fail("must be > 0");
         return std::make_shared<contrail::ComputedTorque>(ctx.nominal, k * contrail::Mat::Identity(n, n),
                                                           contrail::Mat::Identity(n, n));
       }});
  const contrail::Scenario t = contrail::load_scenario_string(contrail::default_scenario_yaml(), "default",
                                                              {"controllers=[{name: pd, type: downstream_pd, k: 25}]"});
  std::printf("registered %s\n", t.controllers.at(0).type.c_str());
  try {
    contrail::load_scenario_string(contrail::default_scenario_yaml(), "default",
                                   {"controllers=[{name: pd, type: downstream_pd, k: -1}]"});
  } catch (const contrail::Error& e) {
    std::printf("refused: %s\n", e.what());
  }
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
if(NOT rc EQUAL 0 OR NOT out MATCHES "loaded paper_cart_pendulum\nregistered downstream_pd\n"
   OR NOT out MATCHES "refused: --set controllers: controllers\\.pd\\.k: must be > 0\n")
  message(FATAL_ERROR "the downstream contrail::contrail project did not run: ${rc}\n${out}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
