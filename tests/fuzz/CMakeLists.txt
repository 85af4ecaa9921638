# Fuzz targets of the parsers (issue 7). Two ways in:
#  - always (host build, any compiler): each target is linked with regress_main.cpp into
#    fuzz_regress_TARGET and ctest replays tests/fuzz/regressions/TARGET and tests/fuzz/seeds/TARGET
#    through it (labels unit, fuzz-regression);
#  - INSOLE_FUZZ=ON with clang (tools/fuzz configures build/fuzz that way, with
#    INSOLE_SANITIZE=fuzzer-no-link,address,undefined for the libraries): libFuzzer binaries
#    fuzz_TARGET, plus a 2000-run smoke test of each (label fuzz) when libFuzzer links.
option(INSOLE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

find_package(nlohmann_json 3 REQUIRED)

set(_fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})
# target -> libraries it needs
set(INSOLE_FUZZ_TARGETS recording replay_record can_frame candump scenario_json board_json config_json serial_link
    CACHE INTERNAL "insole fuzz targets")
set(_libs_recording insole_recording insole_config_json insole_world)
set(_libs_replay_record insole_nav)
set(_libs_can_frame insole_protocol)
set(_libs_candump insole_protocol_host)
set(_libs_serial_link insole_protocol)
set(_libs_scenario_json insole_world)
set(_libs_board_json insole_world)
set(_libs_config_json insole_config_json)
# replay_record includes the firmware app headers directly (header-only format + replay step).
set(_incs_replay_record ${PROJECT_SOURCE_DIR}/firmware/app/include)

if(INSOLE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "INSOLE_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++), got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer)
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
  ]] INSOLE_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT INSOLE_HAVE_LIBFUZZER)
    message(FATAL_ERROR "clang cannot link -fsanitize=fuzzer (Debian: apt-get install libclang-rt-14-dev)")
  endif()
  add_custom_target(fuzz_all)
endif()

foreach(t IN LISTS INSOLE_FUZZ_TARGETS)
  set(_src ${_fuzz_dir}/targets/fuzz_${t}.cpp)
  # Regression replay with the normal compiler and flags.
  add_executable(fuzz_regress_${t} ${_fuzz_dir}/regress_main.cpp ${_src})
  target_include_directories(fuzz_regress_${t} PRIVATE ${_fuzz_dir}/targets ${_incs_${t}})
  target_link_libraries(fuzz_regress_${t} PRIVATE ${_libs_${t}} nlohmann_json::nlohmann_json insole_warnings)
  add_test(NAME fuzz_regress_${t}
           COMMAND fuzz_regress_${t} ${_fuzz_dir}/regressions/${t} ${_fuzz_dir}/seeds/${t})
  set_tests_properties(fuzz_regress_${t} PROPERTIES LABELS "unit;fuzz-regression" TIMEOUT 120)

  if(INSOLE_FUZZ)
    add_executable(fuzz_${t} ${_src})
    target_include_directories(fuzz_${t} PRIVATE ${_fuzz_dir}/targets ${_incs_${t}})
    target_link_libraries(fuzz_${t} PRIVATE ${_libs_${t}} nlohmann_json::nlohmann_json insole_warnings)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_dependencies(fuzz_all fuzz_${t})
    # Smoke run: the committed seeds plus 2000 mutations, in a scratch corpus (the long-running
    # corpus under build/fuzz/corpus is tools/fuzz's).
    set(_smoke ${CMAKE_CURRENT_BINARY_DIR}/smoke/${t})
    add_test(NAME fuzz_smoke_${t}
             COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                     $<TARGET_FILE:fuzz_${t}> -runs=2000 -seed=1 -max_len=4096 -rss_limit_mb=2048
                     ${_fuzz_dir}/seeds/${t})
    set_tests_properties(fuzz_smoke_${t} PROPERTIES LABELS fuzz TIMEOUT 60)
  endif()
endforeach()

# Writes the binary seeds (recording, replay_record) that tests/fuzz/seeds holds; run by hand:
#   build/host/bin/fuzz_make_seeds tests/fuzz/seeds
add_executable(fuzz_make_seeds ${_fuzz_dir}/make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR}/firmware/app/include)
target_link_libraries(fuzz_make_seeds PRIVATE insole_recording insole_world insole_config_json insole_protocol
  nlohmann_json::nlohmann_json insole_warnings)
