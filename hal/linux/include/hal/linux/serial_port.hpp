// A serial device for the board-to-host link: termios raw mode (8N1, no flow control, no echo,
// no line discipline), a baud rate, non-blocking reads with a timeout, and close/reopen after the
// device went away (USB unplug: read gives EOF or EIO, the node disappears, later comes back).
// Also accepts a non-tty path (a FIFO or a regular file, for tests): then the termios settings
// are skipped and reported by is_tty().
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace hal::linux_serial {

enum class ReadStatus : std::uint8_t {
    Data,     // n bytes read (n > 0)
    Timeout,  // nothing within the timeout
    Closed,   // EOF, EIO, hangup: the device went away; close() and reopen
    Error,    // any other errno (errno_value())
};

struct ReadResult {
    ReadStatus status = ReadStatus::Timeout;
    std::size_t n = 0;
};

class SerialPort {
public:
    SerialPort() = default;
    ~SerialPort();
    SerialPort(const SerialPort&) = delete;
    SerialPort& operator=(const SerialPort&) = delete;

    // Opens and configures the device. False on failure, with error() naming the device and the
    // reason (errno_value() keeps the errno: ENOENT while a USB device is unplugged).
    bool open(const std::string& path, unsigned baud);
    void close();
    bool is_open() const { return fd_ >= 0; }
    bool is_tty() const { return tty_; }

    ReadResult read(std::uint8_t* buf, std::size_t cap, int timeout_ms);
    // Writes all n bytes (waits up to timeout_ms for room). False on failure or timeout.
    bool write(const std::uint8_t* buf, std::size_t n, int timeout_ms = 1000);

    const std::string& error() const { return error_; }
    int errno_value() const { return errno_; }
    const std::string& path() const { return path_; }

    // True when baud is one of the termios rates (50 ... 4000000).
    static bool supported_baud(unsigned baud);

private:
    void fail(const char* what);

    int fd_ = -1;
    bool tty_ = false;
    int errno_ = 0;
    std::string path_, error_;
};

}  // namespace hal::linux_serial
