// candump log format: parse, format, writer/reader with line-numbered errors and counters.
#include "insole/protocol/candump.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <unistd.h>
#include <string>

namespace can = insole::protocol::can;
using insole::protocol::CandumpReader;
using insole::protocol::CandumpRecord;
using insole::protocol::CandumpWriter;

namespace {
std::string tmp_path(const char* name) {
    return std::string(::testing::TempDir()) + "insole_" + name + "_" + std::to_string(::getpid());
}
}  // namespace

TEST(Candump, ParsesTheCanonicalLine) {
    CandumpRecord r;
    std::string err;
    ASSERT_TRUE(insole::protocol::parse_candump_line("(1700000000.123456) can0 123#DEADBEEF", r, err)) << err;
    EXPECT_EQ(r.t_us, 1700000000123456);
    EXPECT_EQ(r.iface, "can0");
    EXPECT_EQ(r.frame.id, 0x123u);
    EXPECT_FALSE(r.frame.extended);
    EXPECT_EQ(r.frame.dlc, 4);
    EXPECT_EQ(r.frame.data[0], 0xDE);
    EXPECT_EQ(r.frame.data[3], 0xEF);

    ASSERT_TRUE(insole::protocol::parse_candump_line("(0.5) vcan1 1ABCDEF0#", r, err)) << err;
    EXPECT_TRUE(r.frame.extended);
    EXPECT_EQ(r.frame.id, 0x1ABCDEF0u);
    EXPECT_EQ(r.frame.dlc, 0);
    EXPECT_EQ(r.t_us, 500000);
    ASSERT_TRUE(insole::protocol::parse_candump_line("(1.000001) can0 7FF#R", r, err)) << err;
    EXPECT_TRUE(r.frame.rtr);
    ASSERT_TRUE(insole::protocol::parse_candump_line("(1.000001) can0 100#01.02.03 R", r, err)) << err;
    EXPECT_EQ(r.frame.dlc, 3);
}

TEST(Candump, RejectsMalformedLinesWithAReason) {
    const char* bad[] = {
        "",                                   // empty
        "1700000000.1 can0 123#00",           // no parentheses
        "(17x.1) can0 123#00",                // bad timestamp
        "(1.1) can0",                         // no frame
        "(1.1) can0 12#00",                   // id length
        "(1.1) can0 800#00",                  // standard id out of range
        "(1.1) can0 123#0",                   // odd hex
        "(1.1) can0 123#GG",                  // not hex
        "(1.1) can0 123#000102030405060708",  // 9 bytes
        "(1.1) can0 123##1DEAD",              // CAN FD
        "(1.1) can0 123#00 trailing words",
    };
    for (const char* line : bad) {
        CandumpRecord r;
        std::string err;
        EXPECT_FALSE(insole::protocol::parse_candump_line(line, r, err)) << line;
        EXPECT_FALSE(err.empty()) << line;
    }
}

TEST(Candump, FormatIsTheInverseOfParse) {
    can::Frame f;
    f.id = 0x1F0;
    f.dlc = 8;
    for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(0x10 * i + 0xF);
    const std::string line = insole::protocol::format_candump_line(f, 1700000001000042, "can0");
    EXPECT_EQ(line, "(1700000001.000042) can0 1F0#0F1F2F3F4F5F6F7F");
    CandumpRecord r;
    std::string err;
    ASSERT_TRUE(insole::protocol::parse_candump_line(line, r, err));
    EXPECT_EQ(r.frame.id, f.id);
    for (int i = 0; i < 8; ++i) EXPECT_EQ(r.frame.data[i], f.data[i]);
    f.extended = true;
    f.id = 0x42;
    f.dlc = 1;
    EXPECT_EQ(insole::protocol::format_candump_line(f, 7, "x"), "(0.000007) x 00000042#0F");
}

TEST(Candump, WriterReaderRoundTripCountsUnknownAndMalformed) {
    const std::string path = tmp_path("rt.log");
    {
        CandumpWriter w(path, "can0", 1700000000000000);
        can::StepValues s;
        s.index = 3;
        w.write(can::encode_step(s), 0);
        can::Frame foreign;
        foreign.id = 0x555;
        foreign.dlc = 1;
        w.write(foreign, 1500);
        w.write(can::encode_heartbeat({}, 1), 20000);
        EXPECT_EQ(w.frames(), 3u);
        EXPECT_THROW(w.write(foreign, -1700000000000001), insole::protocol::CandumpError);
        w.close();
    }
    {
        std::ofstream app(path, std::ios::app);
        app << "garbage line\n\n(1700000000.030000) can0 190#0001\n";
    }
    CandumpReader r(path);
    CandumpRecord rec;
    std::size_t n = 0;
    while (r.next(rec)) {
        ++n;
        if (n == 2) {
            EXPECT_EQ(rec.t_us, 1700000000001500);
            EXPECT_EQ(rec.line, 2u);
        }
    }
    EXPECT_EQ(n, 4u);
    EXPECT_EQ(r.records(), 4u);
    EXPECT_EQ(r.unknown_id(), 1u);
    EXPECT_EQ(r.malformed(), 1u);
    ASSERT_EQ(r.issues().size(), 1u);
    EXPECT_EQ(r.issues()[0].line, 4u);
    // The short STEP frame is read fine; it is the decoder that rejects its DLC.
    can::Decoder dec;
    can::Decoded d;
    EXPECT_EQ(dec.decode(rec.frame, d), can::DecodeStatus::BadDlc);
    std::remove(path.c_str());
}

TEST(Candump, OpenErrorsThrow) {
    EXPECT_THROW(CandumpReader("/nonexistent/dir/x.log"), insole::protocol::CandumpError);
    EXPECT_THROW(CandumpWriter("/nonexistent/dir/x.log"), insole::protocol::CandumpError);
}

TEST(Candump, ReaderFromTextCountsLikeAFile) {
    // The in-memory reader (fuzzing) runs the same line loop: numbering, blank lines, issues.
    CandumpReader r = CandumpReader::from_text(
        "(1700000000.000000) can0 190#0001\n\n123#zz\n(1700000000.010000) can0 7FF#\n");
    CandumpRecord rec;
    std::size_t n = 0;
    while (r.next(rec)) ++n;
    EXPECT_EQ(n, 2u);
    EXPECT_EQ(r.records(), 2u);
    EXPECT_EQ(r.lines(), 4u);
    EXPECT_EQ(rec.line, 4u);
    EXPECT_EQ(r.malformed(), 1u);
    ASSERT_EQ(r.issues().size(), 1u);
    EXPECT_EQ(r.issues()[0].line, 3u);
}
