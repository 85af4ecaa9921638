#include "board/semihosting.hpp"

namespace board::semihost {
namespace {
enum Op : std::uint32_t {
    SYS_OPEN = 0x01, SYS_CLOSE = 0x02, SYS_WRITE0 = 0x04, SYS_WRITE = 0x05, SYS_READ = 0x06,
    SYS_FLEN = 0x0C, SYS_GET_CMDLINE = 0x15, SYS_EXIT = 0x18, SYS_EXIT_EXTENDED = 0x20,
};
constexpr std::uint32_t ADP_Stopped_ApplicationExit = 0x20026;

std::int32_t call(std::uint32_t op, const void* arg) {
    register std::uint32_t r0 __asm("r0") = op;
    register const void* r1 __asm("r1") = arg;
    __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return static_cast<std::int32_t>(r0);
}

std::size_t length(const char* s) {
    std::size_t n = 0;
    while (s[n] != '\0') ++n;
    return n;
}
}  // namespace

int open(const char* path, Mode mode) {
    const std::uint32_t args[3] = {reinterpret_cast<std::uint32_t>(path),
                                   static_cast<std::uint32_t>(mode),
                                   static_cast<std::uint32_t>(length(path))};
    return call(SYS_OPEN, args);
}

void close(int handle) {
    const std::uint32_t args[1] = {static_cast<std::uint32_t>(handle)};
    call(SYS_CLOSE, args);
}

std::size_t read(int handle, void* buf, std::size_t n) {
    const std::uint32_t args[3] = {static_cast<std::uint32_t>(handle),
                                   reinterpret_cast<std::uint32_t>(buf),
                                   static_cast<std::uint32_t>(n)};
    const std::int32_t not_read = call(SYS_READ, args);  // bytes NOT read
    if (not_read < 0 || static_cast<std::size_t>(not_read) > n) return 0;
    return n - static_cast<std::size_t>(not_read);
}

std::size_t write(int handle, const void* buf, std::size_t n) {
    const std::uint32_t args[3] = {static_cast<std::uint32_t>(handle),
                                   reinterpret_cast<std::uint32_t>(buf),
                                   static_cast<std::uint32_t>(n)};
    const std::int32_t not_written = call(SYS_WRITE, args);
    if (not_written < 0 || static_cast<std::size_t>(not_written) > n) return 0;
    return n - static_cast<std::size_t>(not_written);
}

long file_length(int handle) {
    const std::uint32_t args[1] = {static_cast<std::uint32_t>(handle)};
    return call(SYS_FLEN, args);
}

void write0(const char* text) { call(SYS_WRITE0, text); }

bool command_line(char* buf, std::size_t n) {
    std::uint32_t args[2] = {reinterpret_cast<std::uint32_t>(buf), static_cast<std::uint32_t>(n)};
    if (n == 0) return false;
    buf[0] = '\0';
    return call(SYS_GET_CMDLINE, args) == 0;
}

int split_command_line(char* buf, const char** argv, int max) {
    int n = 0;
    char* p = buf;
    while (*p != '\0' && n < max) {
        while (*p == ' ') *p++ = '\0';
        if (*p == '\0') break;
        argv[n++] = p;
        while (*p != '\0' && *p != ' ') ++p;
    }
    return n;
}

void exit(int status) {
    const std::uint32_t args[2] = {ADP_Stopped_ApplicationExit, static_cast<std::uint32_t>(status)};
    call(SYS_EXIT_EXTENDED, args);
    call(SYS_EXIT, reinterpret_cast<const void*>(ADP_Stopped_ApplicationExit));  // older hosts
    for (;;) {}
}

}  // namespace board::semihost
