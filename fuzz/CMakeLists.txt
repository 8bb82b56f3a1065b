# libFuzzer target for the scenario loader (-DCONTRAIL_FUZZ=ON, clang only).
# Run it with scripts/fuzz.sh. The library is instrumented for coverage and
# built with ASan + UBSan (-fsanitize=fuzzer-no-link,...); the fuzz target
# links libFuzzer's main (-fsanitize=fuzzer,...).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CONTRAIL_FUZZ needs clang (got ${CMAKE_CXX_COMPILER_ID}): "
                      "configure with CC=clang CXX=clang++, or use scripts/fuzz.sh")
endif()

set(_contrail_fuzz_flags -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g)
foreach(_lib IN LISTS CONTRAIL_LIBRARY_TARGETS)  # the three layers (src/CMakeLists.txt)
  target_compile_options(${_lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined ${_contrail_fuzz_flags})
endforeach()

add_executable(fuzz_scenario fuzz_scenario.cpp)
contrail_warnings(fuzz_scenario)
target_link_libraries(fuzz_scenario PRIVATE contrail::contrail)
target_compile_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address,undefined ${_contrail_fuzz_flags})
target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address,undefined)
