// Helpers shared by the fuzz targets (libFuzzer and the plain regression driver). Every target
// feeds its parser from memory: no file I/O per input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace insole::fuzz {

// A property violation: abort so libFuzzer (or the regression driver) reports it.
[[noreturn]] inline void violated(const char* what) {
    std::fprintf(stderr, "fuzz property violated: %s\n", what);
    std::abort();
}

}  // namespace insole::fuzz
