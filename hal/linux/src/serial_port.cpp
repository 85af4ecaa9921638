#include "hal/linux/serial_port.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

namespace hal::linux_serial {
namespace {

struct BaudEntry {
    unsigned baud;
    speed_t code;
};
constexpr BaudEntry kBauds[] = {
    {50, B50},         {75, B75},         {110, B110},       {134, B134},       {150, B150},
    {200, B200},       {300, B300},       {600, B600},       {1200, B1200},     {1800, B1800},
    {2400, B2400},     {4800, B4800},     {9600, B9600},     {19200, B19200},   {38400, B38400},
    {57600, B57600},   {115200, B115200}, {230400, B230400}, {460800, B460800}, {500000, B500000},
    {576000, B576000}, {921600, B921600}, {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
    {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000}, {4000000, B4000000},
};

bool baud_code(unsigned baud, speed_t& code) {
    for (const BaudEntry& e : kBauds)
        if (e.baud == baud) {
            code = e.code;
            return true;
        }
    return false;
}

}  // namespace

bool SerialPort::supported_baud(unsigned baud) {
    speed_t c;
    return baud_code(baud, c);
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

void SerialPort::fail(const char* what) {
    errno_ = errno;
    error_ = path_ + ": " + what + ": " + std::strerror(errno_);
    close();
}

bool SerialPort::open(const std::string& path, unsigned baud) {
    close();
    path_ = path;
    error_.clear();
    errno_ = 0;
    speed_t code;
    if (!baud_code(baud, code)) {
        errno_ = EINVAL;
        error_ = path + ": unsupported baud rate " + std::to_string(baud);
        return false;
    }
    fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
        fail("cannot open");
        return false;
    }
    termios t{};
    tty_ = ::tcgetattr(fd_, &t) == 0;
    if (!tty_) {
        if (errno != ENOTTY && errno != EINVAL) {
            fail("tcgetattr");
            return false;
        }
        return true;  // FIFO or file: nothing to configure
    }
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB);
    t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (::cfsetispeed(&t, code) != 0 || ::cfsetospeed(&t, code) != 0) {
        fail("cfsetspeed");
        return false;
    }
    if (::tcsetattr(fd_, TCSANOW, &t) != 0) {
        fail("tcsetattr");
        return false;
    }
    ::tcflush(fd_, TCIOFLUSH);
    return true;
}

ReadResult SerialPort::read(std::uint8_t* buf, std::size_t cap, int timeout_ms) {
    ReadResult r;
    if (fd_ < 0) {
        r.status = ReadStatus::Closed;
        return r;
    }
    pollfd p{fd_, POLLIN, 0};
    const int k = ::poll(&p, 1, timeout_ms);
    if (k < 0) {
        if (errno == EINTR) return r;  // a signal: the caller looks at its stop flag
        errno_ = errno;
        r.status = ReadStatus::Error;
        return r;
    }
    if (k == 0) return r;
    const ssize_t n = ::read(fd_, buf, cap);
    if (n > 0) {
        r.status = ReadStatus::Data;
        r.n = static_cast<std::size_t>(n);
        return r;
    }
    if (n == 0) {
        // EOF: the other end closed (FIFO writer gone, pty master closed), or a regular file ended.
        r.status = ReadStatus::Closed;
        return r;
    }
    if (errno == EAGAIN || errno == EINTR) return r;
    errno_ = errno;
    r.status = (errno == EIO || errno == ENXIO || errno == ENODEV) ? ReadStatus::Closed : ReadStatus::Error;
    return r;
}

bool SerialPort::write(const std::uint8_t* buf, std::size_t n, int timeout_ms) {
    std::size_t done = 0;
    while (done < n) {
        if (fd_ < 0) return false;
        const ssize_t k = ::write(fd_, buf + done, n - done);
        if (k > 0) {
            done += static_cast<std::size_t>(k);
            continue;
        }
        if (k < 0 && errno != EAGAIN && errno != EINTR) {
            errno_ = errno;
            return false;
        }
        pollfd p{fd_, POLLOUT, 0};
        if (::poll(&p, 1, timeout_ms) <= 0) return false;
    }
    return true;
}

}  // namespace hal::linux_serial
