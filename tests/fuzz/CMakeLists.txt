# Fuzz targets of the parsers (issue 7). Two ways in:
#  - always (host build, any compiler): each target is linked with regress_main.cpp into
#    fuzz_regress_TARGET and ctest replays tests/fuzz/regressions/TARGET and tests/fuzz/seeds/TARGET
#    through it (labels unit, fuzz-regression);
#  - INSOLE_FUZZ=ON with clang (preset fuzz, which tools/fuzz configures build/fuzz with:
#    INSOLE_SANITIZE=fuzzer-no-link,address,undefined for the libraries): libFuzzer binaries
#    fuzz_TARGET, plus a smoke run of each (label fuzz, smoke.cmake) when libFuzzer links.
# The targets and their input caps: targets.txt.
option(INSOLE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

find_package(nlohmann_json 3 REQUIRED)

set(_fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})
# targets.txt: one target a line with its longest input (-max_len), shared with tools/fuzz.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_fuzz_dir}/targets.txt)
file(STRINGS ${_fuzz_dir}/targets.txt _fuzz_lines REGEX "^[^#]")
set(_fuzz_targets "")     # C++ (libFuzzer)
set(_fuzz_py_targets "")  # Python (atheris, tests/fuzz/py/fuzz_TARGET.py)
foreach(_line IN LISTS _fuzz_lines)
  if(NOT _line MATCHES "^([a-z0-9_]+)[ \t]+([0-9]+)([ \t]+python)?[ \t]*(#.*)?$")
    message(FATAL_ERROR "tests/fuzz/targets.txt: expected 'target max_len [python] [# comment]', got '${_line}'")
  endif()
  if(CMAKE_MATCH_3)
    list(APPEND _fuzz_py_targets ${CMAKE_MATCH_1})
  else()
    list(APPEND _fuzz_targets ${CMAKE_MATCH_1})
  endif()
  set(_max_len_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
endforeach()
# target -> libraries it needs
set(_libs_recording insole_recording insole_config_json insole_world)
set(_libs_replay_record insole_nav insole_protocol)
set(_libs_can_frame insole_protocol)
set(_libs_candump insole_protocol_host)
set(_libs_serial_link insole_protocol)
set(_libs_scenario_json insole_world)
set(_libs_board_json insole_world)
set(_libs_config_json insole_config_json)
set(_libs_calib_json insole_config_json insole_world)
# replay_record: the format is firmware/protocol's; the replay step is the board app's header.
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

foreach(t IN LISTS _fuzz_targets)
  if(NOT DEFINED _libs_${t})
    message(FATAL_ERROR "tests/fuzz/targets.txt names '${t}': set _libs_${t} in tests/fuzz/CMakeLists.txt")
  endif()
  set(_src ${_fuzz_dir}/targets/fuzz_${t}.cpp)
  # Regression replay with the normal compiler and flags. Not in a sanitizer build: the fuzz
  # preset's smoke run replays the same seeds and regressions under ASan + UBSan first (below),
  # and compiling every target again under the host-asan preset cost that stage three minutes.
  if(NOT INSOLE_SANITIZE)
    add_executable(fuzz_regress_${t} ${_fuzz_dir}/regress_main.cpp ${_src})
    target_include_directories(fuzz_regress_${t} PRIVATE ${_fuzz_dir}/targets ${_incs_${t}})
    target_link_libraries(fuzz_regress_${t} PRIVATE ${_libs_${t}} nlohmann_json::nlohmann_json insole_warnings)
    add_test(NAME fuzz_regress_${t}
             COMMAND fuzz_regress_${t} ${_fuzz_dir}/regressions/${t} ${_fuzz_dir}/seeds/${t})
    set_tests_properties(fuzz_regress_${t} PROPERTIES LABELS "unit;fuzz-regression" TIMEOUT 120)
  endif()

  if(INSOLE_FUZZ)
    add_executable(fuzz_${t} ${_src})
    target_include_directories(fuzz_${t} PRIVATE ${_fuzz_dir}/targets ${_incs_${t}})
    target_link_libraries(fuzz_${t} PRIVATE ${_libs_${t}} nlohmann_json::nlohmann_json insole_warnings)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_dependencies(fuzz_all fuzz_${t})
    # Smoke run: the committed seeds and regressions plus 20000 mutations, new inputs in a scratch corpus emptied
    # first (the long-running corpus under build/fuzz/corpus is tools/fuzz's); fails on a crash or
    # a sanitizer report (smoke.cmake). 20000, not 2000: a planted one-byte bug (byte 10 == 0xEE
    # in can_frame, in no seed) took libFuzzer 4564 executions to reach with -seed=1 (1165-14366
    # over seeds 1-4), and 20000 of each of the 8 targets take ~11 s one after the other.
    add_test(NAME fuzz_smoke_${t}
             COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_${t}> -DSEEDS=${_fuzz_dir}/seeds/${t}
                     -DREGRESSIONS=${_fuzz_dir}/regressions/${t}
                     -DSCRATCH=${CMAKE_CURRENT_BINARY_DIR}/smoke/${t} -DMAX_LEN=${_max_len_${t}} -DRUNS=20000
                     -P ${_fuzz_dir}/smoke.cmake)
    set_tests_properties(fuzz_smoke_${t} PROPERTIES LABELS fuzz TIMEOUT 60)
  endif()
endforeach()

# Python targets (the dataset importer, tools/py): atheris from the venv. The regression replay
# runs every committed input once (atheris, like libFuzzer, runs file arguments and exits); the
# smoke run (label fuzz) goes with the C++ ones in the fuzz tree.
set(_fuzz_python ${INSOLE_PYTHON})
if(NOT _fuzz_python)
  set(_fuzz_python ${PROJECT_SOURCE_DIR}/build/venv/bin/python)
endif()
foreach(t IN LISTS _fuzz_py_targets)
  set(_py ${_fuzz_dir}/py/fuzz_${t}.py)
  file(GLOB _inputs LIST_DIRECTORIES false ${_fuzz_dir}/regressions/${t}/* ${_fuzz_dir}/seeds/${t}/*)
  # pyonly as well: it runs none of our compiled code, so the sanitizer stage leaves it out.
  add_test(NAME fuzz_regress_${t} COMMAND ${_fuzz_python} ${_py} ${_inputs})
  set_tests_properties(fuzz_regress_${t} PROPERTIES LABELS "unit;fuzz-regression;pyonly" TIMEOUT 120
                       ENVIRONMENT "${INSOLE_PYTHONPATH}")
  if(INSOLE_FUZZ)
    add_test(NAME fuzz_smoke_${t}
             COMMAND ${CMAKE_COMMAND} "-DFUZZER=${_fuzz_python};${_py}" -DSEEDS=${_fuzz_dir}/seeds/${t}
                     -DSCRATCH=${CMAKE_CURRENT_BINARY_DIR}/smoke/${t} -DMAX_LEN=${_max_len_${t}} -DRUNS=20000
                     -DDICT=${_fuzz_dir}/dicts/${t}.dict -P ${_fuzz_dir}/smoke.cmake)
    set_tests_properties(fuzz_smoke_${t} PROPERTIES LABELS fuzz TIMEOUT 120 ENVIRONMENT "${INSOLE_PYTHONPATH}")
  endif()
endforeach()

# Writes the binary seeds (recording, replay_record) that tests/fuzz/seeds holds; run by hand:
#   build/host/bin/fuzz_make_seeds tests/fuzz/seeds
if(NOT INSOLE_SANITIZE)
  add_executable(fuzz_make_seeds ${_fuzz_dir}/make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE insole_recording insole_world insole_config_json insole_protocol
    nlohmann_json::nlohmann_json insole_warnings)
endif()
