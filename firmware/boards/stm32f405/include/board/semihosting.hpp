// ARM semihosting (BKPT 0xAB on M-profile): host file I/O and exit for the QEMU replay variant.
// Only for the netduinoplus2 image: on a real board without a debugger attached BKPT faults.
#pragma once

#include <cstddef>
#include <cstdint>

namespace board::semihost {

enum class Mode : std::uint32_t { ReadBinary = 1, WriteBinary = 5 };

// Returns a handle >= 0, or -1.
int open(const char* path, Mode mode);
void close(int handle);
// Returns bytes transferred (short on end of file or error).
std::size_t read(int handle, void* buf, std::size_t n);
std::size_t write(int handle, const void* buf, std::size_t n);
long file_length(int handle);
void write0(const char* text);  // to the host console (stdout)
// Fills buf (NUL-terminated) with the command line; false when there is none.
bool command_line(char* buf, std::size_t n);
// Splits buf (a command line) in place at spaces into at most max words; returns how many.
// argv[0] is the image name (QEMU's first -semihosting-config arg=).
int split_command_line(char* buf, const char** argv, int max);
[[noreturn]] void exit(int status);

}  // namespace board::semihost
