#include "big_endian.hpp"
#include "insole/recording/error.hpp"
#include "insole/recording/event_log.hpp"

namespace insole::recording {

using detail::store_be;

EventLogWriter::EventLogWriter(const std::string& path) : path_(path), header_(kEventHeaderBytes) {
    out_.open(path, std::ios::binary | std::ios::trunc);
    if (!out_) throw RecordingError(path + ": cannot open for writing");
}

void EventLogWriter::check(const char* what) {
    if (!out_) throw RecordingError(path_ + ": " + what + " failed");
}

void EventLogWriter::write(const std::string& channel, std::int64_t timestamp_us,
                           const std::uint8_t* data, std::size_t size) {
    if (channel.empty() || channel.size() > static_cast<std::size_t>(kMaxChannelBytes))
        throw RecordingError(path_ + ": invalid channel name '" + channel + "'");
    if (size > 0x7fffffffu) throw RecordingError(path_ + ": event on " + channel + " too large");
    store_be(header_.data(), kEventSyncWord, 4);
    store_be(header_.data() + 4, static_cast<std::uint64_t>(next_number_), 8);
    store_be(header_.data() + 12, static_cast<std::uint64_t>(timestamp_us), 8);
    store_be(header_.data() + 20, channel.size(), 4);
    store_be(header_.data() + 24, size, 4);
    out_.write(reinterpret_cast<const char*>(header_.data()), static_cast<std::streamsize>(header_.size()));
    out_.write(channel.data(), static_cast<std::streamsize>(channel.size()));
    out_.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    check("write");
    ++next_number_;
}

void EventLogWriter::flush() {
    if (!out_.is_open()) return;
    out_.flush();
    check("flush");
}

void EventLogWriter::close() {
    if (!out_.is_open()) return;
    out_.flush();
    check("flush");
    out_.close();
    check("close");
}

}  // namespace insole::recording
