# cmake -DDIR=<lcmtypes/cpp/insole> -P lcm_harden.cmake
# lcm-gen 1.3.1's C++ string decode checks a string's length prefix only against the bytes left:
#     if(__x_len__ > maxlen - pos) return -1;
#     this->x.assign(buf + offset + pos, __x_len__ - 1);
# A length <= 0 passes; 0 makes assign() throw, INT32_MIN overflows `- 1` into INT32_MAX and
# assign() reads 2 GB past the buffer (found by fuzz_recording). An encoded string is at least its
# terminating NUL, so every such check is rewritten to also refuse a length below 1. Fails when a
# generated header decodes a string with no check left unrewritten (a changed lcm-gen output).
file(GLOB headers "${DIR}/*.hpp")
foreach(h IN LISTS headers)
  file(READ "${h}" text)
  string(REGEX REPLACE "if\\(__([A-Za-z0-9_]+)_len__ > maxlen - pos\\) return -1;"
         "if(__\\1_len__ < 1 || __\\1_len__ > maxlen - pos) return -1;" hardened "${text}")
  string(REGEX MATCHALL "_len__ - 1\\)" assigns "${hardened}")
  string(REGEX MATCHALL "_len__ < 1 \\|\\|" guards "${hardened}")
  list(LENGTH assigns n_assign)
  list(LENGTH guards n_guard)
  if(NOT n_assign EQUAL n_guard)
    message(FATAL_ERROR "lcm_harden: ${h}: ${n_assign} string decodes but ${n_guard} length checks rewritten")
  endif()
  if(NOT hardened STREQUAL text)
    file(WRITE "${h}" "${hardened}")
  endif()
endforeach()
