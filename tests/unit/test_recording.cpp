// Recording reader/writer: round trip, damage handling, validation.
#include "insole/recording/error.hpp"
#include "insole/recording/event_log.hpp"
#include "insole/recording/recording.hpp"
#include "recording_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace insole::test {
namespace {

using recording::load_recording;
using recording::RecordingError;

// Byte offset of each event (sync word) in a well-formed log.
std::vector<std::uint64_t> event_offsets(const std::string& path) {
    recording::EventLogReader r(path);
    recording::Event ev;
    std::vector<std::uint64_t> offsets;
    while (r.next(ev)) offsets.push_back(ev.offset);
    EXPECT_EQ(r.damage(), "");
    return offsets;
}

TEST(Recording, WriteReadRoundTrip) {
    const std::string path = temp_path("rt.lcm");
    const auto samples = make_samples(50);
    recording::RecordingWriter w(path, make_info(R"({"noise": {"gyro_noise_rad_s": 0.002}})"));
    for (const auto& s : samples) w.write(s);
    w.close();

    const auto rec = load_recording(path);
    EXPECT_EQ(rec.info.format, recording::kRecordingFormat);
    EXPECT_EQ(rec.info.dataset, "unit_test");
    EXPECT_EQ(rec.info.nominal_rate_hz, 400.0);
    EXPECT_EQ(rec.info.json, R"({"noise": {"gyro_noise_rad_s": 0.002}})");
    ASSERT_EQ(rec.samples.size(), samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const auto& a = samples[i];
        const auto& b = rec.samples[i].imu;
        EXPECT_EQ(b.t_us, a.t_us);
        EXPECT_EQ(b.source_row, a.source_row);
        EXPECT_EQ(b.mag_valid, a.mag_valid);
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(b.accel[k], a.accel[k]);
            EXPECT_EQ(b.gyro[k], a.gyro[k]);
            EXPECT_EQ(b.mag[k], a.mag[k]);
        }
        EXPECT_EQ(rec.samples[i].event_number, static_cast<std::int64_t>(i + 1));  // event 0 is the info
    }
    EXPECT_EQ(rec.report.events, 51u);
    EXPECT_EQ(rec.report.samples_accepted, 50u);
    EXPECT_EQ(rec.report.samples_rejected(), 0u);
    EXPECT_EQ(rec.report.problem_count, 0u);
    EXPECT_EQ(rec.report.damage, "");
}

TEST(Recording, EventFramingIsTheLcmLogFormat) {
    const std::string path = temp_path("frame.lcm");
    write_recording(path, make_samples(1));
    const auto bytes = read_bytes(path);
    ASSERT_GE(bytes.size(), recording::kEventHeaderBytes);
    const auto u8 = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(bytes[i])); };
    EXPECT_EQ(u8(0), 0xEDu);
    EXPECT_EQ(u8(1), 0xA1u);
    EXPECT_EQ(u8(2), 0xDAu);
    EXPECT_EQ(u8(3), 0x01u);
    // Channel length (big-endian int32 at byte 20) and the channel name after the header.
    EXPECT_EQ(u8(20) << 24 | u8(21) << 16 | u8(22) << 8 | u8(23), recording::kInfoChannel.size());
    EXPECT_EQ(std::string(bytes.begin() + 28, bytes.begin() + 28 + 11), recording::kInfoChannel);
}

TEST(Recording, TruncatedFileKeepsValidPrefixAndReportsOffset) {
    const std::string path = temp_path("trunc.lcm");
    write_recording(path, make_samples(10));
    const auto offsets = event_offsets(path);
    auto bytes = read_bytes(path);
    const std::size_t last = offsets.back();
    const std::size_t event_size = bytes.size() - last;
    bytes.resize(bytes.size() - 5);  // cut into the last event's payload
    write_bytes(path, bytes);

    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 9u);
    EXPECT_EQ(rec.report.valid_bytes, last);
    EXPECT_EQ(rec.report.damage, path + ": byte " + std::to_string(last) + ": truncated event (need " +
                                     std::to_string(event_size) + " bytes, " + std::to_string(event_size - 5) +
                                     " left)");
}

TEST(Recording, TruncatedHeader) {
    const std::string path = temp_path("trunc_head.lcm");
    write_recording(path, make_samples(3));
    const auto offsets = event_offsets(path);
    auto bytes = read_bytes(path);
    bytes.resize(offsets.back() + 10);
    write_bytes(path, bytes);

    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 2u);
    EXPECT_EQ(rec.report.damage, path + ": byte " + std::to_string(offsets.back()) +
                                     ": truncated event header (need 28 bytes, 10 left)");
}

TEST(Recording, CorruptedSyncWordStopsWithPrefix) {
    const std::string path = temp_path("sync.lcm");
    write_recording(path, make_samples(10));
    const auto offsets = event_offsets(path);
    auto bytes = read_bytes(path);
    bytes[offsets[5] + 1] = 0x00;  // event 5 = sample 4
    write_bytes(path, bytes);

    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 4u);
    EXPECT_EQ(rec.report.damage, path + ": byte " + std::to_string(offsets[5]) +
                                     ": bad sync word 0xED00DA01 (expected 0xEDA1DA01)");
}

TEST(Recording, CorruptedLengthIsReported) {
    const std::string path = temp_path("len.lcm");
    write_recording(path, make_samples(4));
    const auto offsets = event_offsets(path);
    auto bytes = read_bytes(path);
    bytes[offsets[2] + 20] = static_cast<char>(0x80);  // negative channel length
    write_bytes(path, bytes);

    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 1u);
    EXPECT_TRUE(has_substr(rec.report.damage, "byte " + std::to_string(offsets[2]) + ": corrupted event header"));
}

TEST(Recording, UnknownChannelsAreSkippedAndCounted) {
    const std::string path = temp_path("unknown.lcm");
    {
        recording::EventLogWriter log(path);
        const auto put = [&log](const std::string& channel, const auto& msg) {
            std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
            msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
            log.write(channel, 0, buf.data(), buf.size());
        };
        put(recording::kInfoChannel, make_info());
        put(recording::kImuChannel, make_sample(0));
        const std::uint8_t junk[3] = {1, 2, 3};
        log.write("OTHER", 0, junk, sizeof junk);
        log.write("OTHER", 0, junk, sizeof junk);
        log.write("CAMERA", 0, junk, 0);
        put(recording::kImuChannel, make_sample(1));
        log.close();
    }
    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 2u);
    EXPECT_EQ(rec.report.unknown_channel_events, 3u);
    EXPECT_EQ(rec.report.unknown_channels.at("OTHER"), 2u);
    EXPECT_EQ(rec.report.unknown_channels.at("CAMERA"), 1u);
    EXPECT_EQ(rec.report.damage, "");
}

TEST(Recording, UndecodableImuPayloadIsCounted) {
    const std::string path = temp_path("undecodable.lcm");
    {
        recording::RecordingWriter w(path, make_info());
        w.write(make_sample(0));
        w.close();
    }
    {
        // Append an IMU event whose payload is garbage (wrong fingerprint).
        std::vector<std::uint8_t> junk(61, 0x5A);
        std::ofstream app(path, std::ios::binary | std::ios::app);
        const char head[] = {'\xED', '\xA1', '\xDA', '\x01', 0, 0, 0, 0, 0, 0, 0, 9, 0, 0, 0, 0, 0, 0, 0, 0,
                             0, 0, 0, 10, 0, 0, 0, 61};
        app.write(head, sizeof head);
        app.write("INSOLE_IMU", 10);
        app.write(reinterpret_cast<const char*>(junk.data()), static_cast<std::streamsize>(junk.size()));
    }
    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 1u);
    EXPECT_EQ(rec.report.undecodable_events, 1u);
    ASSERT_EQ(rec.report.problems.size(), 1u);
    EXPECT_TRUE(has_substr(rec.report.problems[0], "event 9"));
    EXPECT_EQ(rec.report.damage, "");
}

TEST(Recording, NonFiniteSampleRejectedWithItsRow) {
    const std::string path = temp_path("nan.lcm");
    auto samples = make_samples(10);
    samples[3].source_row = 1234;
    samples[3].gyro[1] = std::numeric_limits<float>::quiet_NaN();
    samples[6].accel[0] = std::numeric_limits<float>::infinity();
    samples[7].mag_valid = 0;  // a NaN magnetometer that is not valid is irrelevant
    samples[7].mag[0] = std::numeric_limits<float>::quiet_NaN();
    write_recording(path, samples);

    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 8u);
    EXPECT_EQ(rec.report.nonfinite_samples, 2u);
    ASSERT_EQ(rec.report.problems.size(), 2u);
    EXPECT_TRUE(has_substr(rec.report.problems[0], "source row 1234: non-finite gyro"));
    EXPECT_TRUE(has_substr(rec.report.problems[0], "event 4"));
    EXPECT_TRUE(has_substr(rec.report.problems[1], "source row 6: non-finite accel"));
    for (const auto& s : rec.samples) EXPECT_NE(s.imu.source_row, 1234);
}

TEST(Recording, NonMonotonicTimeRejected) {
    const std::string path = temp_path("time.lcm");
    auto samples = make_samples(6);
    samples[2].t_us = samples[1].t_us;        // repeated
    samples[3].t_us = samples[0].t_us - 10;   // backwards
    write_recording(path, samples);

    const auto rec = load_recording(path);
    ASSERT_EQ(rec.samples.size(), 4u);
    EXPECT_EQ(rec.report.time_not_increasing, 2u);
    EXPECT_TRUE(has_substr(rec.report.problems.at(0), "source row 2: time does not increase (t_us 2500 after 2500)"));
    EXPECT_TRUE(has_substr(rec.report.problems.at(1), "source row 3: time does not increase"));
    EXPECT_EQ(rec.samples[2].imu.source_row, 4);
}

TEST(Recording, ProblemMessagesAreCappedButCounted) {
    const std::string path = temp_path("many.lcm");
    auto samples = make_samples(300);
    for (auto& s : samples) s.t_us = 0;
    write_recording(path, samples);
    const auto rec = load_recording(path);
    EXPECT_EQ(rec.samples.size(), 1u);
    EXPECT_EQ(rec.report.problem_count, 299u);
    EXPECT_EQ(rec.report.problems.size(), recording::ReadReport::kMaxProblems);
}

TEST(Recording, NotARecordingIsAnError) {
    const std::string missing = temp_path("missing.lcm");
    EXPECT_THROW(recording::RecordingReader r(missing), RecordingError);

    const std::string empty = temp_path("empty.lcm");
    write_bytes(empty, {});
    try {
        recording::RecordingReader r(empty);
        FAIL() << "no exception";
    } catch (const RecordingError& e) {
        EXPECT_TRUE(has_substr(e.what(), "empty file"));
    }

    const std::string imu_first = temp_path("imu_first.lcm");
    {
        recording::EventLogWriter log(imu_first);
        const auto s = make_sample(0);
        std::vector<std::uint8_t> buf(static_cast<std::size_t>(s.getEncodedSize()));
        s.encode(buf.data(), 0, static_cast<int>(buf.size()));
        log.write(recording::kImuChannel, 0, buf.data(), buf.size());
    }
    try {
        recording::RecordingReader r(imu_first);
        FAIL() << "no exception";
    } catch (const RecordingError& e) {
        EXPECT_TRUE(has_substr(e.what(), "first event is on channel 'INSOLE_IMU'"));
    }

    const std::string garbage = temp_path("garbage.lcm");
    write_bytes(garbage, std::vector<char>(100, 'x'));
    try {
        recording::RecordingReader r(garbage);
        FAIL() << "no exception";
    } catch (const RecordingError& e) {
        EXPECT_TRUE(has_substr(e.what(), garbage + ": byte 0: bad sync word"));
    }
}

TEST(Recording, BadInfoIsAnError) {
    const std::string path = temp_path("rate.lcm");
    auto info = make_info();
    info.nominal_rate_hz = 0.0;
    recording::RecordingWriter(path, info).close();
    EXPECT_THROW(recording::RecordingReader r(path), RecordingError);

    info = make_info();
    info.format = "something-else/7";
    recording::RecordingWriter(path, info).close();
    EXPECT_THROW(recording::RecordingReader r(path), RecordingError);
}

// The in-memory reader (bench, soak) yields what the file reader yields, damage included.
TEST(Recording, MemoryImageReadsLikeTheFile) {
    const std::string path = temp_path("memory.lcm");
    auto samples = make_samples(12);
    samples[4].t_us = samples[3].t_us;  // one problem, so the messages are compared too
    write_recording(path, samples);
    auto bytes = read_bytes(path);
    bytes.resize(bytes.size() - 3);  // and a truncated last event
    write_bytes(path, bytes);
    const std::vector<std::uint8_t> image(bytes.begin(), bytes.end());

    recording::RecordingReader from_file(path);
    recording::RecordingReader from_memory(image.data(), image.size(), path);
    EXPECT_EQ(from_memory.info().json, from_file.info().json);
    recording::Sample a, b;
    int n = 0;
    while (from_file.next(a)) {
        ASSERT_TRUE(from_memory.next(b));
        EXPECT_EQ(b.imu.t_us, a.imu.t_us);
        EXPECT_EQ(b.imu.source_row, a.imu.source_row);
        EXPECT_EQ(b.event_number, a.event_number);
        ++n;
    }
    EXPECT_FALSE(from_memory.next(b));
    EXPECT_EQ(n, 10);  // 12 - the repeated time - the truncated last
    EXPECT_EQ(from_memory.report().damage, from_file.report().damage);
    EXPECT_EQ(from_memory.report().valid_bytes, from_file.report().valid_bytes);
    ASSERT_EQ(from_memory.report().problems.size(), 1u);
    EXPECT_EQ(from_memory.report().problems[0], from_file.report().problems[0]);
    EXPECT_TRUE(has_substr(from_memory.report().problems[0], "source row 4: time does not increase"));
}

TEST(Recording, EmptyMemoryImageIsAnError) {
    EXPECT_THROW(recording::RecordingReader(nullptr, 0, "empty.lcm"), RecordingError);
}

}  // namespace
}  // namespace insole::test
