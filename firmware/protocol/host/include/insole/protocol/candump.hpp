// candump log files (`candump -l` format), host side:
//   (1700000000.123456) can0 123#DEADBEEF
// Standard ids are 3 hex digits, extended ids 8; `123#R` is a remote frame. CAN FD (`##`) is
// not part of our classic-CAN protocol and is reported as malformed.
#pragma once

#include "insole/protocol/can.hpp"

#include <cstdint>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace insole::protocol {

class CandumpError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct CandumpRecord {
    std::int64_t t_us = 0;  // timestamp in microseconds (as written: epoch or relative)
    std::string iface;
    can::Frame frame;
    std::size_t line = 0;   // 1-based line number in the file
};

// One line -> record; false with a reason in `error` when the line is malformed.
bool parse_candump_line(std::string_view line, CandumpRecord& out, std::string& error);
// Record -> one line without the newline.
std::string format_candump_line(const can::Frame& frame, std::int64_t t_us, std::string_view iface);

class CandumpWriter {
public:
    // Throws CandumpError when the file cannot be created. epoch_us is added to every t_us so
    // navigator time (since start) can be written as wall-clock time, as candump does.
    explicit CandumpWriter(const std::string& path, std::string iface = "can0", std::int64_t epoch_us = 0);
    // Throws CandumpError on a write failure or a negative timestamp.
    void write(const can::Frame& frame, std::int64_t t_us);
    void close();  // flushes and checks; also done by the destructor (without throwing)
    ~CandumpWriter();
    std::size_t frames() const { return frames_; }

private:
    std::ofstream out_;
    std::string path_, iface_;
    std::int64_t epoch_us_;
    std::size_t frames_ = 0;
};

struct CandumpIssue {
    std::size_t line;
    std::string message;
};

// Streams the records of a log; a malformed line is skipped, counted and remembered with its
// line number (the first kMaxIssues), an id that is not an insole message is counted.
class CandumpReader {
public:
    static constexpr std::size_t kMaxIssues = 100;
    explicit CandumpReader(const std::string& path);  // throws CandumpError when unreadable
    // The same on a log already in memory (tests, fuzzing); the text is copied.
    static CandumpReader from_text(std::string text);
    bool next(CandumpRecord& rec);

    std::size_t lines() const { return line_; }
    std::size_t records() const { return records_; }
    std::size_t malformed() const { return malformed_; }
    std::size_t unknown_id() const { return unknown_id_; }
    const std::vector<CandumpIssue>& issues() const { return issues_; }

private:
    explicit CandumpReader(std::unique_ptr<std::istream> in) : in_(std::move(in)) {}
    std::unique_ptr<std::istream> in_;
    std::size_t line_ = 0, records_ = 0, malformed_ = 0, unknown_id_ = 0;
    std::vector<CandumpIssue> issues_;
};

}  // namespace insole::protocol
