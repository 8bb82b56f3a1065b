# The `contrail` command-line tool: argument parsing only, all work is done by
# the library's app layer (io/scenario.hpp, io/run.hpp).
find_package(CLI11 CONFIG REQUIRED)
add_executable(contrail_cli contrail.cpp)
target_link_libraries(contrail_cli PRIVATE contrail::app contrail::mpi CLI11::CLI11)
set_target_properties(contrail_cli PROPERTIES OUTPUT_NAME contrail)
if(CONTRAIL_STATIC_RUNTIME)  # the C++ runtime linked in (CMakeLists.txt, the option)
  target_link_options(contrail_cli PRIVATE -static-libstdc++ -static-libgcc)
endif()
contrail_warnings(contrail_cli)
install(TARGETS contrail_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
