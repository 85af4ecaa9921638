#include "big_endian.hpp"
#include "insole/recording/error.hpp"
#include "insole/recording/event_log.hpp"

#include <array>
#include <cstdio>
#include <cstring>

namespace insole::recording {

using detail::load_be;

EventLogReader::EventLogReader(const std::string& path) : path_(path) {
    in_.open(path, std::ios::binary);
    if (!in_) throw RecordingError(path + ": cannot open for reading");
    in_.seekg(0, std::ios::end);
    const std::streamoff end = in_.tellg();
    in_.seekg(0, std::ios::beg);
    if (!in_ || end < 0) throw RecordingError(path + ": cannot determine the file size");
    size_ = static_cast<std::uint64_t>(end);
}

EventLogReader::EventLogReader(const std::uint8_t* bytes, std::size_t size, const std::string& name)
    : path_(name), mem_(bytes), size_(size) {
    static const std::uint8_t kEmpty = 0;
    if (mem_ == nullptr) mem_ = &kEmpty;  // an empty image, still in memory mode
}

bool EventLogReader::read(void* to, std::size_t n) {
    if (mem_ == nullptr) return static_cast<bool>(in_.read(static_cast<char*>(to), static_cast<std::streamsize>(n)));
    // Callers never ask beyond size_ (every length is checked against the bytes left first).
    // An empty event payload comes with `to` == data() of an empty vector, which may be null:
    // memcpy with a null pointer is undefined even for 0 bytes.
    if (n == 0) return true;
    std::memcpy(to, mem_ + pos_, n);
    pos_ += n;
    return true;
}

bool EventLogReader::fail(std::uint64_t at, const std::string& what) {
    damage_ = path_ + ": byte " + std::to_string(at) + ": " + what;
    done_ = true;
    return false;
}

bool EventLogReader::next(Event& ev) {
    if (done_) return false;
    const std::uint64_t left = size_ - offset_;
    if (left == 0) {
        done_ = true;
        return false;
    }
    const auto need_msg = [left](std::uint64_t need, const char* what) {
        return std::string(what) + " (need " + std::to_string(need) + " bytes, " +
               std::to_string(left) + " left)";
    };

    std::array<std::uint8_t, kEventHeaderBytes> h{};
    const std::size_t head = left < h.size() ? static_cast<std::size_t>(left) : h.size();
    if (!read(h.data(), head)) return fail(offset_, "read error");
    if (head >= 4) {
        const auto sync = static_cast<std::uint32_t>(load_be(h.data(), 4));
        if (sync != kEventSyncWord) {
            char buf[80];
            std::snprintf(buf, sizeof buf, "bad sync word 0x%08X (expected 0x%08X)", sync,
                          kEventSyncWord);
            return fail(offset_, buf);
        }
    }
    if (head < h.size()) return fail(offset_, need_msg(kEventHeaderBytes, "truncated event header"));

    const auto channel_len = static_cast<std::int32_t>(load_be(h.data() + 20, 4));
    const auto data_len = static_cast<std::int32_t>(load_be(h.data() + 24, 4));
    if (channel_len <= 0 || channel_len > kMaxChannelBytes)
        return fail(offset_, "corrupted event header (channel length " + std::to_string(channel_len) + ")");
    if (data_len < 0)
        return fail(offset_, "corrupted event header (data length " + std::to_string(data_len) + ")");
    const std::uint64_t need = kEventHeaderBytes + static_cast<std::uint64_t>(channel_len) +
                               static_cast<std::uint64_t>(data_len);
    if (need > left) return fail(offset_, need_msg(need, "truncated event"));

    ev.offset = offset_;
    ev.number = static_cast<std::int64_t>(load_be(h.data() + 4, 8));
    ev.timestamp_us = static_cast<std::int64_t>(load_be(h.data() + 12, 8));
    ev.channel.resize(static_cast<std::size_t>(channel_len));
    ev.data.resize(static_cast<std::size_t>(data_len));
    const bool ok = read(ev.channel.data(), static_cast<std::size_t>(channel_len)) &&
                    read(ev.data.data(), static_cast<std::size_t>(data_len));
    if (!ok) return fail(offset_, "read error");
    offset_ += need;
    return true;
}

}  // namespace insole::recording
