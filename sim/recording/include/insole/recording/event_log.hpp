// LCM event log (the file format of lcm-logger / lcm-logplayer), read and written by us.
// Per event, big-endian: uint32 sync 0xEDA1DA01, int64 event number, int64 timestamp (us),
// int32 channel length, int32 data length, channel bytes, data bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace insole::recording {

inline constexpr std::uint32_t kEventSyncWord = 0xEDA1DA01u;
inline constexpr std::size_t kEventHeaderBytes = 28;
inline constexpr std::int32_t kMaxChannelBytes = 1024;  // LCM itself allows far less

struct Event {
    std::uint64_t offset = 0;        // byte offset of the sync word in the file
    std::int64_t number = 0;         // event number as stored
    std::int64_t timestamp_us = 0;
    std::string channel;
    std::vector<std::uint8_t> data;
};

// Streams a log one event at a time; memory use is one event.
class EventLogReader {
public:
    // Throws RecordingError when the file cannot be opened.
    explicit EventLogReader(const std::string& path);
    // Reads a log already in memory (benchmarks, soak: disk out of the loop); `name` stands for
    // the path in messages. The bytes must outlive the reader.
    EventLogReader(const std::uint8_t* bytes, std::size_t size, const std::string& name);

    // Reads the next event. Returns false at the end of the file, or at the first truncated or
    // corrupted event; damage() is then non-empty, e.g.
    // "rec.lcm: byte 12345: truncated event (need 88 bytes, 20 left)".
    bool next(Event& ev);

    const std::string& damage() const { return damage_; }
    const std::string& path() const { return path_; }
    std::uint64_t file_size() const { return size_; }
    std::uint64_t valid_bytes() const { return offset_; }  // end of the last good event

private:
    bool fail(std::uint64_t at, const std::string& what);
    bool read(void* to, std::size_t n);  // from the file or the memory image

    std::string path_;
    std::ifstream in_;
    const std::uint8_t* mem_ = nullptr;  // non-null: the log is this memory image
    std::uint64_t size_ = 0;
    std::uint64_t offset_ = 0;
    std::size_t pos_ = 0;  // memory mode: next byte to read
    std::string damage_;
    bool done_ = false;
};

// Writes a log; event numbers count from 0. Throws RecordingError on any I/O failure.
class EventLogWriter {
public:
    explicit EventLogWriter(const std::string& path);  // creates or truncates

    void write(const std::string& channel, std::int64_t timestamp_us, const std::uint8_t* data,
               std::size_t size);
    void close();  // flushes and checks; also done (without throwing) by the destructor
    void flush();  // hands everything written so far to the OS (the file is valid up to here)

    const std::string& path() const { return path_; }

private:
    void check(const char* what);

    std::string path_;
    std::ofstream out_;
    std::int64_t next_number_ = 0;
    std::vector<std::uint8_t> header_;
};

}  // namespace insole::recording
