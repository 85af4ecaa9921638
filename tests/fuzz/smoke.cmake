# ctest's smoke run of one libFuzzer target (label fuzz; tests/fuzz/CMakeLists.txt):
#   cmake -DFUZZER=bin/fuzz_T -DSEEDS=tests/fuzz/seeds/T [-DREGRESSIONS=tests/fuzz/regressions/T]
#         -DSCRATCH=DIR -DMAX_LEN=N -DRUNS=N -P smoke.cmake
# Runs the committed seeds and regression inputs (once each), then RUNS mutations, with new inputs going to the emptied scratch
# corpus DIR/corpus: libFuzzer writes what it finds into its first corpus directory, and the seeds
# must stay as committed. A crash input lands in DIR (kept until the next run). Fails on any
# non-zero exit of the fuzzer (a crash, a sanitizer report, a leak, out of memory) and on a seed
# longer than MAX_LEN (libFuzzer would cut it without a word).
foreach(v FUZZER SEEDS SCRATCH MAX_LEN RUNS)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "smoke.cmake: -D${v}= is missing")
  endif()
endforeach()
file(GLOB seeds LIST_DIRECTORIES false "${SEEDS}/*")
if(NOT seeds)
  message(FATAL_ERROR "smoke: no seeds in ${SEEDS}")
endif()
# The regression inputs (crashes found and fixed) are a second corpus directory, when there are any.
set(corpora "${SEEDS}")
if(DEFINED REGRESSIONS AND IS_DIRECTORY "${REGRESSIONS}")
  file(GLOB regressions LIST_DIRECTORIES false "${REGRESSIONS}/*")
  if(regressions)
    list(APPEND seeds ${regressions})
    list(APPEND corpora "${REGRESSIONS}")
  endif()
endif()
foreach(s IN LISTS seeds)
  file(SIZE "${s}" n)
  if(n GREATER MAX_LEN)
    message(FATAL_ERROR "smoke: input ${s} is ${n} bytes, above the cap ${MAX_LEN} (tests/fuzz/targets.txt)")
  endif()
endforeach()
file(REMOVE_RECURSE "${SCRATCH}")
file(MAKE_DIRECTORY "${SCRATCH}/corpus")
set(ENV{ASAN_OPTIONS} "detect_leaks=1")
set(dict_arg "")
if(DEFINED DICT AND EXISTS "${DICT}")
  set(dict_arg "-dict=${DICT}")
endif()
execute_process(
  COMMAND ${FUZZER} ${dict_arg} -runs=${RUNS} -seed=1 -max_len=${MAX_LEN} -rss_limit_mb=2048
          "-artifact_prefix=${SCRATCH}/" "${SCRATCH}/corpus" ${corpora}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "smoke: ${FUZZER} exited with ${rc} (crash input, if any, under ${SCRATCH})")
endif()
