#include "insole/recording/error.hpp"
#include "insole/recording/recording.hpp"

namespace insole::recording {

RecordingWriter::RecordingWriter(const std::string& path, const insole::recording_info_t& info)
    : log_(path) {
    put(kInfoChannel, 0, info);
}

template <typename T>
void RecordingWriter::put(const std::string& channel, std::int64_t timestamp_us, const T& msg) {
    const int size = msg.getEncodedSize();
    buf_.resize(static_cast<std::size_t>(size));
    if (msg.encode(buf_.data(), 0, size) != size)
        throw RecordingError(log_.path() + ": cannot encode an event for " + channel);
    log_.write(channel, timestamp_us, buf_.data(), buf_.size());
}

void RecordingWriter::write(const insole::imu_sample_t& sample) { put(kImuChannel, sample.t_us, sample); }

void RecordingWriter::write(const insole::raw_frame_t& frame) { put(kRawChannel, frame.t_us, frame); }

void RecordingWriter::write(const insole::driver_health_t& health) { put(kDriverChannel, health.t_us, health); }

}  // namespace insole::recording
