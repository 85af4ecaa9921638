// Serial link framing (firmware/protocol/serial_link): CRC, COBS, record codecs, and the streaming
// decoder's error classes and resync.
#include "insole/protocol/serial_link.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

namespace sl = insole::protocol::link;
using Event = sl::Decoder::Event;

namespace {

sl::RawRecord sample_raw(std::uint32_t k) {
    sl::RawRecord r;
    r.t_us = 2500u * k + 7u;
    r.frame = k;
    r.alive = 0xFB;
    for (int i = 0; i < sl::kImus; ++i) {
        for (int a = 0; a < 3; ++a) {
            r.imu[i].accel[a] = static_cast<std::int16_t>(1000 * a - 16384 + static_cast<int>(k) + i);
            r.imu[i].gyro[a] = static_cast<std::int16_t>(-a * 77 + i);  // includes zeros
            r.imu[i].mag[a] = static_cast<std::int16_t>(i * 100 - 300 + a);
        }
        r.imu[i].temp = static_cast<std::int16_t>(2100 + i);
        r.imu[i].st1 = (k + static_cast<std::uint32_t>(i)) % 2 ? sl::kSt1Drdy : 0;
        r.imu[i].st2 = i == 3 ? sl::kSt2Hofl : 0;
    }
    return r;
}

std::vector<std::uint8_t> framed_raw(std::uint32_t k, std::uint16_t seq) {
    std::vector<std::uint8_t> out(sl::kMaxEncoded);
    out.resize(sl::frame(sl::RecordType::Raw, seq, sample_raw(k), out.data(), out.size()));
    return out;
}

struct Fed {
    std::vector<sl::RawRecord> raws;
    std::vector<Event> errors;
    std::vector<std::uint8_t> unknown;
};

Fed feed_all(sl::Decoder& d, const std::vector<std::uint8_t>& bytes) {
    Fed f;
    for (std::uint8_t b : bytes) {
        const Event e = d.feed(b);
        if (e == Event::Record) {
            if (d.record().type == static_cast<std::uint8_t>(sl::RecordType::Raw)) {
                sl::RawRecord r;
                EXPECT_TRUE(sl::decode(d.record().payload, d.record().size, r));
                f.raws.push_back(r);
            }
        } else if (e != Event::None) {
            f.errors.push_back(e);
            if (e == Event::UnknownType) f.unknown.push_back(d.record().type);
        }
    }
    return f;
}

bool same(const sl::RawRecord& a, const sl::RawRecord& b) {
    std::uint8_t x[sl::kRawPayload], y[sl::kRawPayload];
    sl::encode(a, x);
    sl::encode(b, y);
    return std::memcmp(x, y, sizeof(x)) == 0;
}

}  // namespace

TEST(SerialLink, Crc16CcittFalseCheckValue) {
    const char* s = "123456789";
    EXPECT_EQ(sl::crc16(reinterpret_cast<const std::uint8_t*>(s), 9), 0x29B1);
}

TEST(SerialLink, CobsRoundTripsEdgeCases) {
    std::vector<std::vector<std::uint8_t>> cases = {{}, {0}, {0, 0}, {1}, {1, 0, 2}, {0, 1, 0}};
    for (std::size_t n : {253u, 254u, 255u, 508u, 509u}) {
        std::vector<std::uint8_t> v(n);
        for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(1 + i % 255);
        cases.push_back(v);
        v[n / 2] = 0;
        cases.push_back(v);
    }
    for (const auto& in : cases) {
        std::vector<std::uint8_t> enc(in.size() + in.size() / 254 + 1), dec(in.size() + 1);
        const std::size_t m = sl::cobs_encode(in.data(), in.size(), enc.data(), enc.size());
        ASSERT_GT(m, 0u) << in.size();
        for (std::size_t i = 0; i < m; ++i) ASSERT_NE(enc[i], 0) << "size " << in.size();
        const long n = sl::cobs_decode(enc.data(), m, dec.data(), dec.size());
        ASSERT_EQ(n, static_cast<long>(in.size()));
        EXPECT_TRUE(std::equal(in.begin(), in.end(), dec.begin()));
    }
}

TEST(SerialLink, CobsRejectsMalformed) {
    std::uint8_t out[16];
    const std::uint8_t past_end[] = {5, 1, 2};
    EXPECT_EQ(sl::cobs_decode(past_end, sizeof(past_end), out, sizeof(out)), -1);
    const std::uint8_t zero[] = {3, 1, 0};
    EXPECT_EQ(sl::cobs_decode(zero, sizeof(zero), out, sizeof(out)), -1);
}

TEST(SerialLink, RawRecordSizeAndRoundTrip) {
    EXPECT_EQ(sl::kRawPayload, 185u);
    const auto bytes = framed_raw(42, 9);
    // 3 header + 185 payload + 2 CRC = 190 bytes, one COBS overhead byte, one delimiter.
    EXPECT_EQ(bytes.size(), 192u);
    EXPECT_EQ(bytes.back(), 0);
    sl::Decoder d;
    const Fed f = feed_all(d, bytes);
    ASSERT_EQ(f.raws.size(), 1u);
    EXPECT_TRUE(same(f.raws[0], sample_raw(42)));
    EXPECT_EQ(d.record().seq, 9);
    EXPECT_EQ(d.counters().errors(), 0u);
}

TEST(SerialLink, EveryTypedRecordRoundTrips) {
    std::uint8_t buf[sl::kMaxEncoded];
    sl::Decoder d;
    auto one = [&](sl::RecordType t, std::size_t n) {
        Event e = Event::None;
        for (std::size_t i = 0; i < n; ++i) e = d.feed(buf[i]);
        EXPECT_EQ(e, Event::Record);
        EXPECT_EQ(d.record().type, static_cast<std::uint8_t>(t));
    };
    sl::PoseRecord p;
    p.t_us = 123456;
    p.pos[0] = 1.5f;
    p.vel[2] = -0.25f;
    p.euler[2] = 3.0f;
    p.steps = 17;
    p.flags = sl::kPoseStance | sl::kPoseNavigating;
    one(sl::RecordType::Pose, sl::frame(sl::RecordType::Pose, 1, p, buf, sizeof(buf)));
    sl::PoseRecord p2;
    ASSERT_TRUE(sl::decode(d.record().payload, d.record().size, p2));
    EXPECT_EQ(p2.t_us, p.t_us);
    EXPECT_EQ(p2.pos[0], 1.5f);
    EXPECT_EQ(p2.vel[2], -0.25f);
    EXPECT_EQ(p2.euler[2], 3.0f);
    EXPECT_EQ(p2.steps, 17u);
    EXPECT_EQ(p2.flags, p.flags);

    sl::StepRecord s;
    s.index = 5;
    s.dp[1] = 0.7f;
    s.dyaw = -0.1f;
    one(sl::RecordType::Step, sl::frame(sl::RecordType::Step, 2, s, buf, sizeof(buf)));
    sl::StepRecord s2;
    ASSERT_TRUE(sl::decode(d.record().payload, d.record().size, s2));
    EXPECT_EQ(s2.index, 5u);
    EXPECT_EQ(s2.dp[1], 0.7f);
    EXPECT_EQ(s2.dyaw, -0.1f);

    sl::HealthRecord h;
    h.link_dropped = 321;
    h.commands_bad = 2;
    h.mode = 3;
    one(sl::RecordType::Health, sl::frame(sl::RecordType::Health, 3, h, buf, sizeof(buf)));
    sl::HealthRecord h2;
    ASSERT_TRUE(sl::decode(d.record().payload, d.record().size, h2));
    EXPECT_EQ(h2.link_dropped, 321u);
    EXPECT_EQ(h2.commands_bad, 2u);
    EXPECT_EQ(h2.mode, 3);

    sl::CommandRecord c;
    c.mode = sl::StreamMode::Pose;
    one(sl::RecordType::Command, sl::frame(sl::RecordType::Command, 4, c, buf, sizeof(buf)));
    sl::CommandRecord c2;
    ASSERT_TRUE(sl::decode(d.record().payload, d.record().size, c2));
    EXPECT_EQ(c2.mode, sl::StreamMode::Pose);

    sl::AckRecord a;
    a.command_seq = 0xFFFF;
    a.status = sl::AckStatus::BadCrc;
    a.mode = sl::StreamMode::Raw;
    one(sl::RecordType::Ack, sl::frame(sl::RecordType::Ack, 5, a, buf, sizeof(buf)));
    sl::AckRecord a2;
    ASSERT_TRUE(sl::decode(d.record().payload, d.record().size, a2));
    EXPECT_EQ(a2.command_seq, 0xFFFF);
    EXPECT_EQ(a2.status, sl::AckStatus::BadCrc);
    EXPECT_EQ(a2.mode, sl::StreamMode::Raw);
    EXPECT_EQ(d.counters().records, 5u);
    EXPECT_EQ(d.counters().seq_gaps, 0u);
    EXPECT_FALSE(sl::decode(d.record().payload, d.record().size - 1, a2));

    sl::LoopRecord l;  // every field distinct, so a swapped pair fails
    std::uint32_t* lf[] = {&l.t_us, &l.frames, &l.overruns, &l.max_frame_us, &l.fusion_empty, &l.nav_dropped,
                           &l.spi_errors, &l.who_am_i_failures, &l.mag_id_failures, &l.imu_reinits, &l.imu_frames,
                           &l.tx_bytes, &l.tx_budget_frames, &l.rx_errors};
    for (std::uint32_t i = 0; i < 14; ++i) *lf[i] = 0x01020304u * (i + 1);
    one(sl::RecordType::Loop, sl::frame(sl::RecordType::Loop, 6, l, buf, sizeof(buf)));
    ASSERT_EQ(d.record().size, sl::kLoopPayload);
    sl::LoopRecord l2;
    ASSERT_TRUE(sl::decode(d.record().payload, d.record().size, l2));
    const std::uint32_t* lf2[] = {&l2.t_us, &l2.frames, &l2.overruns, &l2.max_frame_us, &l2.fusion_empty,
                                  &l2.nav_dropped, &l2.spi_errors, &l2.who_am_i_failures, &l2.mag_id_failures,
                                  &l2.imu_reinits, &l2.imu_frames, &l2.tx_bytes, &l2.tx_budget_frames, &l2.rx_errors};
    for (int i = 0; i < 14; ++i) EXPECT_EQ(*lf2[i], *lf[i]) << "field " << i;
    EXPECT_FALSE(sl::decode(d.record().payload, d.record().size - 1, l2));
    EXPECT_EQ(d.counters().records, 6u);
    EXPECT_EQ(d.counters().seq_gaps, 0u);
}

TEST(SerialLink, CorruptedByteIsACrcErrorAndTheNextRecordDecodes) {
    std::vector<std::uint8_t> s;
    for (std::uint32_t k = 0; k < 3; ++k) {
        const auto r = framed_raw(k, static_cast<std::uint16_t>(k));
        s.insert(s.end(), r.begin(), r.end());
    }
    s[192 + 50] ^= 0x10;  // inside record 1, a data byte: COBS stays valid, the CRC does not
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.raws.size(), 2u);
    EXPECT_EQ(f.raws[0].frame, 0u);
    EXPECT_EQ(f.raws[1].frame, 2u);
    ASSERT_EQ(f.errors.size(), 1u);
    EXPECT_EQ(f.errors[0], Event::CrcError);
    EXPECT_EQ(d.counters().crc_errors, 1u);
    EXPECT_EQ(d.counters().seq_gaps, 1u);  // record 1 is missing
}

TEST(SerialLink, MalformedCobsIsCounted) {
    // A code byte that points past the delimiter.
    const std::vector<std::uint8_t> s = {0x09, 0x01, 0x02, 0x00};
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.errors.size(), 1u);
    EXPECT_EQ(f.errors[0], Event::CobsError);
    EXPECT_EQ(d.counters().cobs_errors, 1u);
}

TEST(SerialLink, UnknownTypeAndBadLengthAreCounted) {
    std::uint8_t buf[sl::kMaxEncoded];
    const std::uint8_t payload[4] = {1, 2, 3, 4};
    std::vector<std::uint8_t> s;
    std::size_t n = sl::frame_record(0x42, 0, payload, 4, buf, sizeof(buf));
    s.insert(s.end(), buf, buf + n);
    n = sl::frame_record(static_cast<std::uint8_t>(sl::RecordType::Raw), 1, payload, 4, buf, sizeof(buf));
    s.insert(s.end(), buf, buf + n);
    const auto r = framed_raw(7, 2);
    s.insert(s.end(), r.begin(), r.end());
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.errors.size(), 2u);
    EXPECT_EQ(f.errors[0], Event::UnknownType);
    EXPECT_EQ(f.unknown[0], 0x42);
    EXPECT_EQ(f.errors[1], Event::BadLength);
    ASSERT_EQ(f.raws.size(), 1u);
    EXPECT_EQ(d.counters().unknown_type, 1u);
    EXPECT_EQ(d.counters().bad_length, 1u);
    EXPECT_EQ(d.counters().seq_gaps, 0u);
}

TEST(SerialLink, ShortRecordIsCounted) {
    const std::vector<std::uint8_t> s = {0x03, 0x11, 0x22, 0x00};  // decodes to 2 bytes
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.errors.size(), 1u);
    EXPECT_EQ(f.errors[0], Event::ShortRecord);
}

TEST(SerialLink, OversizeFrameIsDroppedUntilTheNextDelimiter) {
    std::vector<std::uint8_t> s(sl::kMaxEncoded + 100, 0x55);
    s.push_back(0);
    const auto r = framed_raw(1, 0);
    s.insert(s.end(), r.begin(), r.end());
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.errors.size(), 1u);
    EXPECT_EQ(f.errors[0], Event::Oversize);
    ASSERT_EQ(f.raws.size(), 1u);
    EXPECT_EQ(d.counters().oversize, 1u);
    EXPECT_EQ(d.counters().skipped_bytes, sl::kMaxEncoded + 100);
}

TEST(SerialLink, LinkCutMidRecordThenResync) {
    // The first record is cut after 80 bytes (no delimiter): the partial bytes run into the next
    // record, which fails, and the decoder is back in step at the one after.
    std::vector<std::uint8_t> s;
    const auto r0 = framed_raw(0, 0);
    s.insert(s.end(), r0.begin(), r0.begin() + 80);
    for (std::uint32_t k = 1; k < 4; ++k) {
        const auto r = framed_raw(k, static_cast<std::uint16_t>(k));
        s.insert(s.end(), r.begin(), r.end());
    }
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.raws.size(), 2u);
    EXPECT_EQ(f.raws[0].frame, 2u);
    EXPECT_EQ(f.raws[1].frame, 3u);
    EXPECT_EQ(d.counters().errors(), 1u);
}

TEST(SerialLink, JoinMidStreamSkipsToTheFirstDelimiter) {
    const auto r0 = framed_raw(0, 0), r1 = framed_raw(1, 1);
    std::vector<std::uint8_t> s(r0.begin() + 100, r0.end());
    s.insert(s.end(), r1.begin(), r1.end());
    sl::Decoder d(false);
    const Fed f = feed_all(d, s);
    ASSERT_EQ(f.raws.size(), 1u);
    EXPECT_EQ(f.raws[0].frame, 1u);
    EXPECT_EQ(d.counters().errors(), 0u);
    EXPECT_EQ(d.counters().skipped_bytes, r0.size() - 101);
}

TEST(SerialLink, RandomCorruptionNeverCrashesAndEveryGoodRecordIsExact) {
    std::vector<std::uint8_t> s;
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        const auto r = framed_raw(static_cast<std::uint32_t>(k), static_cast<std::uint16_t>(k));
        s.insert(s.end(), r.begin(), r.end());
    }
    std::uint32_t x = 12345;
    int flips = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        x = x * 1664525u + 1013904223u;
        if ((x >> 8) % 1000 == 0) {
            s[i] = static_cast<std::uint8_t>(x >> 24);
            ++flips;
        }
    }
    sl::Decoder d;
    const Fed f = feed_all(d, s);
    for (const auto& r : f.raws) EXPECT_TRUE(same(r, sample_raw(r.frame)));
    EXPECT_GT(f.raws.size(), static_cast<std::size_t>(n) * 6 / 10);
    EXPECT_LE(f.raws.size() + d.counters().seq_gaps, static_cast<std::size_t>(n));
    EXPECT_GT(d.counters().errors(), 0u);
    std::printf("random corruption: %d bytes replaced, %zu of %d records good, errors %llu (crc %llu cobs %llu), "
                "gaps %llu\n",
                flips, f.raws.size(), n, static_cast<unsigned long long>(d.counters().errors()),
                static_cast<unsigned long long>(d.counters().crc_errors),
                static_cast<unsigned long long>(d.counters().cobs_errors),
                static_cast<unsigned long long>(d.counters().seq_gaps));
}

TEST(SerialLink, SequenceGapsWrapAround) {
    std::vector<std::uint8_t> s;
    for (std::uint16_t seq : {std::uint16_t{65534}, std::uint16_t{65535}, std::uint16_t{0}, std::uint16_t{3}}) {
        const auto r = framed_raw(seq, seq);
        s.insert(s.end(), r.begin(), r.end());
    }
    sl::Decoder d;
    feed_all(d, s);
    EXPECT_EQ(d.counters().records, 4u);
    EXPECT_EQ(d.counters().seq_gaps, 2u);
}

// Not a timed test: prints the decoder's throughput (re-measure with
// build/host/bin/test_serial_link --gtest_filter=*Throughput*).
TEST(SerialLink, DecoderThroughput) {
    std::vector<std::uint8_t> s;
    for (std::uint32_t k = 0; k < 5000; ++k) {
        const auto r = framed_raw(k, static_cast<std::uint16_t>(k));
        s.insert(s.end(), r.begin(), r.end());
    }
    sl::Decoder d;
    const auto t0 = std::chrono::steady_clock::now();
    const Fed f = feed_all(d, s);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(f.raws.size(), 5000u);
    std::printf("decoder throughput: %.1f MB/s, %.0f raw records/s (%zu bytes in %.4f s)\n", s.size() / sec / 1e6,
                5000 / sec, s.size(), sec);
}

// ---- board side --------------------------------------------------------------------------
#include "insole/protocol/board_link.hpp"

namespace {

std::vector<std::uint8_t> command_bytes(sl::StreamMode m, std::uint16_t seq) {
    std::vector<std::uint8_t> out(sl::kMaxEncoded + 1);
    out[0] = 0;  // the host's leading delimiter
    sl::CommandRecord c;
    c.mode = m;
    out.resize(1 + sl::frame(sl::RecordType::Command, seq, c, out.data() + 1, out.size() - 1));
    return out;
}

// Drains the board's queue through a host decoder; returns the acks.
std::vector<sl::AckRecord> drain_acks(sl::BoardLink& b, sl::Decoder& host, std::size_t* raws = nullptr) {
    std::vector<sl::AckRecord> acks;
    while (b.pending() > 0) {
        if (host.feed(b.pop()) != Event::Record) continue;
        if (host.record().type == static_cast<std::uint8_t>(sl::RecordType::Ack)) {
            sl::AckRecord a;
            EXPECT_TRUE(sl::decode(host.record().payload, host.record().size, a));
            acks.push_back(a);
        } else if (raws && host.record().type == static_cast<std::uint8_t>(sl::RecordType::Raw)) {
            ++*raws;
        }
    }
    return acks;
}

}  // namespace

TEST(BoardLink, CommandSelectsTheStreamAndIsAcked) {
    sl::BoardLink b;
    sl::Decoder host;
    EXPECT_FALSE(b.send_raw(sample_raw(0)));  // Off until a command
    for (std::uint8_t x : command_bytes(sl::StreamMode::Raw, 77)) b.on_rx(x);
    auto acks = drain_acks(b, host);
    ASSERT_EQ(acks.size(), 1u);
    EXPECT_EQ(acks[0].command_seq, 77);
    EXPECT_EQ(acks[0].status, sl::AckStatus::Ok);
    EXPECT_EQ(acks[0].mode, sl::StreamMode::Raw);
    EXPECT_TRUE(b.send_raw(sample_raw(1)));
    EXPECT_FALSE(b.send_pose(sl::PoseRecord{}));  // raw only
    std::size_t raws = 0;
    drain_acks(b, host, &raws);
    EXPECT_EQ(raws, 1u);
    EXPECT_EQ(b.counters().commands_ok, 1u);
}

TEST(BoardLink, CommandWithBadCrcIsNaked) {
    sl::BoardLink b;
    sl::Decoder host;
    auto cmd = command_bytes(sl::StreamMode::Both, 5);
    cmd[3] ^= 0x01;  // a payload/CRC byte, COBS still valid
    for (std::uint8_t x : cmd) b.on_rx(x);
    auto acks = drain_acks(b, host);
    ASSERT_EQ(acks.size(), 1u);
    EXPECT_EQ(acks[0].status, sl::AckStatus::BadCrc);
    EXPECT_EQ(acks[0].command_seq, 0xFFFF);
    EXPECT_EQ(acks[0].mode, sl::StreamMode::Off);  // the mode did not change
    EXPECT_EQ(b.counters().commands_bad, 1u);
    // An out-of-range mode is NAKed as unknown.
    for (std::uint8_t x : command_bytes(static_cast<sl::StreamMode>(9), 6)) b.on_rx(x);
    acks = drain_acks(b, host);
    ASSERT_EQ(acks.size(), 1u);
    EXPECT_EQ(acks[0].status, sl::AckStatus::UnknownCommand);
    EXPECT_EQ(acks[0].command_seq, 6);
}

TEST(BoardLink, FullQueueDropsWholeRecordsAndHealthReportsThem) {
    sl::BoardLink b(sl::StreamMode::Both);
    std::size_t queued = 0;
    for (std::uint32_t k = 0; k < 40; ++k) queued += b.send_raw(sample_raw(k)) ? 1 : 0;
    EXPECT_EQ(queued, sl::BoardLink::kQueueBytes / 192);  // 21 records of 192 bytes fit
    EXPECT_EQ(b.counters().dropped, 40 - queued);
    sl::Decoder host;
    std::size_t raws = 0;
    drain_acks(b, host, &raws);
    EXPECT_EQ(raws, queued);
    ASSERT_TRUE(b.send_raw(sample_raw(40)));  // the gap is visible to the host
    ASSERT_TRUE(b.send_health(sl::HealthRecord{}));
    sl::HealthRecord h;
    bool got = false;
    while (b.pending() > 0)
        if (host.feed(b.pop()) == Event::Record && host.record().type == static_cast<std::uint8_t>(sl::RecordType::Health))
            got = sl::decode(host.record().payload, host.record().size, h);
    ASSERT_TRUE(got);
    EXPECT_EQ(h.link_dropped, 40 - queued);
    EXPECT_EQ(h.raw_sent, queued + 1);
    EXPECT_EQ(host.counters().seq_gaps, 40 - queued);
}
