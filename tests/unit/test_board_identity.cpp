// The board side of identity and floor (docs/protocol.md#serial-identity, #config-sector,
// #can-node): the config sector on the host fake flash (blank, corrupt, power cut, a sector that
// ignores writes), SetIdentity over BoardLink with refusals by field, the PoseFloor record (and an
// older Pose record read as "no floor"), and the CAN node ids, INSOLE_FLOOR and INSOLE_IDENTITY.
#include "hal/flash.hpp"
#include "insole/app/config_store.hpp"
#include "insole/protocol/board_link.hpp"
#include "insole/protocol/can.hpp"
#include "insole/protocol/streamer.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace sl = insole::protocol::link;
namespace can = insole::protocol::can;
using insole::app::ConfigStore;
using insole::protocol::Foot;
using Flash = hal::FakeFlashSector<1024>;

namespace {

sl::BoardIdentity baker() {
    sl::BoardIdentity b;
    b.wearer.id = 7;
    b.wearer.foot = Foot::Left;
    insole::protocol::set_name(b.wearer, "Baker", 5);
    b.can_node = 1;
    return b;
}

bool same(const sl::BoardIdentity& a, const sl::BoardIdentity& b) {
    return a.wearer.id == b.wearer.id && a.wearer.foot == b.wearer.foot && a.can_node == b.can_node &&
           std::memcmp(a.wearer.name, b.wearer.name, sizeof a.wearer.name) == 0;
}

// Every record the board queued, decoded.
std::vector<sl::DecodedRecord> drain(sl::BoardLink& b, sl::Decoder& d, std::vector<std::vector<std::uint8_t>>& keep) {
    std::vector<sl::DecodedRecord> out;
    while (b.pending() > 0)
        if (d.feed(b.pop()) == sl::Decoder::Event::Record) {
            keep.emplace_back(d.record().payload, d.record().payload + d.record().size);
            sl::DecodedRecord r = d.record();
            r.payload = keep.back().data();
            out.push_back(r);
        }
    return out;
}

void send(sl::BoardLink& b, const sl::SetIdentityRecord& r, std::uint16_t seq) {
    std::uint8_t buf[sl::kMaxEncoded];
    const std::size_t n = sl::frame(sl::RecordType::SetIdentity, seq, r, buf, sizeof buf);
    b.on_rx(0);
    for (std::size_t i = 0; i < n; ++i) b.on_rx(buf[i]);
}

sl::IdentityRecord reply(sl::BoardLink& b) {
    sl::Decoder d(false);
    std::vector<std::vector<std::uint8_t>> keep;
    sl::IdentityRecord id;
    int n = 0;
    for (const auto& r : drain(b, d, keep))
        if (r.type == static_cast<std::uint8_t>(sl::RecordType::Identity)) {
            EXPECT_TRUE(sl::decode(r.payload, r.size, id));
            ++n;
        }
    EXPECT_EQ(n, 1);
    return id;
}

}  // namespace

TEST(ConfigStore, BlankSectorGivesTheUnknownWearer) {
    Flash f;
    ConfigStore s(f);
    sl::BoardIdentity id = baker();
    EXPECT_EQ(s.load(id), sl::ConfigSource::Blank);
    EXPECT_EQ(id.wearer.id, 0);
    EXPECT_EQ(id.wearer.foot, Foot::Unknown);
    EXPECT_EQ(id.can_node, 0);
}

TEST(ConfigStore, SaveThenLoadRoundTrips) {
    Flash f;
    ConfigStore s(f);
    ASSERT_TRUE(s.save(baker()));
    sl::BoardIdentity back;
    EXPECT_EQ(s.load(back), sl::ConfigSource::Flash);
    EXPECT_TRUE(same(back, baker()));
    // A second write erases first (NOR: programming alone could only clear bits).
    sl::BoardIdentity other = baker();
    other.wearer.id = 40000;
    other.wearer.foot = Foot::Right;
    ASSERT_TRUE(s.save(other));
    EXPECT_EQ(s.load(back), sl::ConfigSource::Flash);
    EXPECT_TRUE(same(back, other));
    EXPECT_EQ(f.erases(), 2u);
}

TEST(ConfigStore, EveryCorruptionGivesDefaultsNeverACrash) {
    Flash good;
    ConfigStore(good).save(baker());
    // Any single byte of the 48-byte block changed: the magic, version, length, a field or the CRC.
    for (std::size_t i = 0; i < ConfigStore::kBlockBytes - 2; ++i) {  // the last two are padding
        Flash f;
        std::memcpy(f.bytes(), good.bytes(), f.size());
        f.bytes()[i] ^= 0x20;
        sl::BoardIdentity id = baker();
        EXPECT_EQ(ConfigStore(f).load(id), sl::ConfigSource::Corrupt) << "byte " << i;
        EXPECT_EQ(id.wearer.id, 0) << "byte " << i;
    }
    // All zeros (QEMU's flash past the image), a future version with a right CRC, a bad field
    // under a right CRC.
    Flash z;
    z.fill(0);
    sl::BoardIdentity id;
    EXPECT_EQ(ConfigStore(z).load(id), sl::ConfigSource::Corrupt);
    std::uint8_t b[ConfigStore::kBlockBytes];
    ConfigStore::encode(baker(), b);
    b[4] = 2;  // version 2
    const std::uint16_t crc = sl::crc16(b, ConfigStore::kCrcAt);
    b[44] = static_cast<std::uint8_t>(crc);
    b[45] = static_cast<std::uint8_t>(crc >> 8);
    Flash v;
    std::memcpy(v.bytes(), b, sizeof b);
    EXPECT_EQ(ConfigStore(v).load(id), sl::ConfigSource::Corrupt);
    ConfigStore::encode(baker(), b);
    b[10] = 3;  // foot 3
    const std::uint16_t crc2 = sl::crc16(b, ConfigStore::kCrcAt);
    b[44] = static_cast<std::uint8_t>(crc2);
    b[45] = static_cast<std::uint8_t>(crc2 >> 8);
    Flash g;
    std::memcpy(g.bytes(), b, sizeof b);
    EXPECT_EQ(ConfigStore(g).load(id), sl::ConfigSource::Corrupt);
}

TEST(ConfigStore, PowerCutOrIgnoredWritesAreReportedAndLeaveDefaults) {
    for (std::size_t cut = 0; cut < ConfigStore::kBlockBytes; cut += 4) {
        Flash f;
        ConfigStore s(f);
        f.set_program_budget(cut);
        EXPECT_FALSE(s.save(baker())) << cut;
        sl::BoardIdentity id;
        const sl::ConfigSource src = s.load(id);
        EXPECT_TRUE(src == sl::ConfigSource::Corrupt || src == sl::ConfigSource::Blank) << cut;
        EXPECT_EQ(id.wearer.id, 0);
    }
    Flash q;
    q.set_ignore_program(true);
    EXPECT_FALSE(ConfigStore(q).save(baker()));  // the read-back catches it
    Flash e;
    e.set_fail_erase(true);
    EXPECT_FALSE(ConfigStore(e).save(baker()));
}

TEST(BoardLinkIdentity, AcceptsStoresAndAnswersWithTheIdentityInForce) {
    Flash f;
    ConfigStore store(f);
    sl::BoardLink b;
    b.set_store(&store);
    send(b, sl::set_identity_record(baker()), 41);
    const sl::IdentityRecord r = reply(b);
    EXPECT_EQ(r.command_seq, 41);
    EXPECT_EQ(r.status, sl::IdentityStatus::Ok);
    EXPECT_EQ(r.source, sl::ConfigSource::Flash);
    EXPECT_EQ(r.fields.wearer_id, 7);
    EXPECT_EQ(std::string(r.fields.name, r.fields.name_length), "Baker");
    sl::BoardIdentity back;
    EXPECT_EQ(store.load(back), sl::ConfigSource::Flash);
    EXPECT_TRUE(same(back, baker()));
    EXPECT_EQ(b.counters().commands_ok, 1u);
}

TEST(BoardLinkIdentity, RefusesBadFieldsByNameAndKeepsTheOldOne) {
    Flash f;
    ConfigStore store(f);
    sl::BoardLink b;
    b.set_store(&store);
    b.set_identity(baker(), sl::ConfigSource::Flash);
    struct Case {
        sl::SetIdentityRecord r;
        sl::IdentityStatus want;
        const char* field;
    };
    std::vector<Case> cases;
    sl::SetIdentityRecord r = sl::set_identity_record(baker());
    r.foot = 3;
    cases.push_back({r, sl::IdentityStatus::BadFoot, "foot"});
    r = sl::set_identity_record(baker());
    r.name_length = 32;
    cases.push_back({r, sl::IdentityStatus::BadName, "name"});
    r = sl::set_identity_record(baker());
    r.name[1] = '\n';
    cases.push_back({r, sl::IdentityStatus::BadName, "name"});
    r = sl::set_identity_record(baker());
    r.name[1] = static_cast<char>(0xC0);  // overlong UTF-8 lead
    cases.push_back({r, sl::IdentityStatus::BadName, "name"});
    r = sl::set_identity_record(baker());
    r.name[20] = 'x';  // a byte past the length
    cases.push_back({r, sl::IdentityStatus::BadName, "name"});
    r = sl::set_identity_record(baker());
    r.can_node = 7;
    cases.push_back({r, sl::IdentityStatus::BadCanNode, "can_node"});
    r = sl::set_identity_record(baker());
    r.wearer_id = 0;
    cases.push_back({r, sl::IdentityStatus::BadWearerId, "wearer_id"});
    std::uint16_t seq = 100;
    for (const Case& c : cases) {
        send(b, c.r, seq);
        const sl::IdentityRecord got = reply(b);
        EXPECT_EQ(got.command_seq, seq);
        EXPECT_EQ(got.status, c.want) << c.field;
        EXPECT_STREQ(sl::identity_status_field(got.status), c.field);
        EXPECT_EQ(got.fields.wearer_id, 7) << c.field;  // unchanged
        ++seq;
    }
    EXPECT_EQ(f.erases(), 0u);  // nothing refused reached the flash
    EXPECT_EQ(b.counters().commands_bad, cases.size());
    // Clearing is allowed: id 0, no name, foot unknown.
    sl::SetIdentityRecord clear;
    send(b, clear, 200);
    EXPECT_EQ(reply(b).status, sl::IdentityStatus::Ok);
    EXPECT_FALSE(b.identity().wearer.configured());
}

TEST(BoardLinkIdentity, AFlashThatDoesNotTakeTheWriteIsSaid) {
    Flash f;
    f.set_ignore_program(true);
    ConfigStore store(f);
    sl::BoardLink b;
    b.set_store(&store);
    send(b, sl::set_identity_record(baker()), 5);
    const sl::IdentityRecord r = reply(b);
    EXPECT_EQ(r.status, sl::IdentityStatus::FlashFailed);
    EXPECT_EQ(r.source, sl::ConfigSource::Unsaved);
    EXPECT_EQ(r.fields.wearer_id, 7);  // in force until reset, and said so
}

TEST(BoardLinkIdentity, TheStreamCommandIsAnsweredWithTheIdentity) {
    sl::BoardLink b;
    b.set_identity(baker(), sl::ConfigSource::Flash);
    sl::CommandRecord c;
    c.mode = sl::StreamMode::Pose;
    std::uint8_t buf[sl::kMaxEncoded];
    const std::size_t n = sl::frame(sl::RecordType::Command, 3, c, buf, sizeof buf);
    b.on_rx(0);
    for (std::size_t i = 0; i < n; ++i) b.on_rx(buf[i]);
    sl::Decoder d(false);
    std::vector<std::vector<std::uint8_t>> keep;
    const auto recs = drain(b, d, keep);
    ASSERT_EQ(recs.size(), 2u);
    EXPECT_EQ(recs[0].type, static_cast<std::uint8_t>(sl::RecordType::Ack));
    EXPECT_EQ(recs[1].type, static_cast<std::uint8_t>(sl::RecordType::Identity));
}

TEST(PoseFloorRecord, RoundTripsAndAnOlderPoseRecordReadsAsNoFloor) {
    sl::PoseFloorRecord p;
    p.pose.t_us = 123456;
    p.pose.pos[2] = -6.4f;
    p.floor = -2;
    p.floor_confidence = sl::floor_confidence_code(0.87f);
    EXPECT_EQ(p.floor_confidence, 174);
    std::uint8_t buf[sl::kMaxPayload];
    sl::encode(p, buf);
    sl::PoseFloorRecord q;
    ASSERT_TRUE(sl::decode(buf, sl::kPoseFloorPayload, q));
    EXPECT_EQ(q.floor, -2);
    EXPECT_FLOAT_EQ(sl::floor_confidence_value(q.floor_confidence), 0.87f);
    EXPECT_FLOAT_EQ(q.pose.pos[2], -6.4f);
    // An older board's 45-byte Pose payload.
    sl::encode(p.pose, buf);
    sl::PoseFloorRecord old;
    old.floor = 5;
    ASSERT_TRUE(sl::decode(buf, sl::kPosePayload, old));
    EXPECT_EQ(old.floor, 0);
    EXPECT_EQ(old.floor_confidence, 0);
    EXPECT_EQ(old.pose.t_us, 123456u);
    EXPECT_FALSE(sl::decode(buf, sl::kPosePayload + 1, old));
    // Confidence clamps: NaN and negatives to 0, above 1 to 200.
    EXPECT_EQ(sl::floor_confidence_code(std::nanf("")), 0);
    EXPECT_EQ(sl::floor_confidence_code(-1.0f), 0);
    EXPECT_EQ(sl::floor_confidence_code(3.0f), 200);
    // Wire size: 48 payload + 3 header + 2 CRC + COBS + delimiter.
    std::uint8_t framed[sl::kMaxEncoded];
    EXPECT_EQ(sl::frame(sl::RecordType::PoseFloor, 1, p, framed, sizeof framed), 55u);
}

TEST(CanNode, IdsCarryTheNodeAndNodeZeroIsTheOriginal) {
    EXPECT_EQ(can::node_id(can::kIdPosePos, 0), 0x180u);
    EXPECT_EQ(can::node_id(can::kIdPosePos, 1), 0x280u);
    EXPECT_EQ(can::node_id(can::kIdHeartbeat, 6), 0x7F0u);
    for (std::uint8_t node = 0; node <= can::kMaxNode; ++node)
        for (const auto& m : can::kMessages) {
            std::uint32_t base = 0;
            std::uint8_t got = 99;
            ASSERT_TRUE(can::split_id(can::node_id(m.id, node), base, got));
            EXPECT_EQ(base, m.id);
            EXPECT_EQ(got, node);
            EXPECT_EQ(can::find_message(can::node_id(m.id, node)), &m);
        }
    std::uint32_t base;
    std::uint8_t node;
    EXPECT_FALSE(can::split_id(0x080, base, node));  // bits 8..10 zero: not ours
    EXPECT_EQ(can::find_message(0x7FF), nullptr);
}

TEST(CanNode, StreamerStampsTheNodeAndOnlyObeysItsOwnCommands) {
    can::Streamer s;
    s.set_identity(7, 1, static_cast<std::uint8_t>(sl::ConfigSource::Flash), 2);
    insole::nav::NavOutput<float> o;
    o.t_us = 0;
    o.floor = 3;
    o.floor_confidence = 0.5f;
    can::Frame f[can::Streamer::kMaxFramesPerOutput];
    const std::size_t n = s.on_output(o, can::HealthValues{}, f, can::Streamer::kMaxFramesPerOutput);
    ASSERT_EQ(n, 7u);  // pose x3, floor, health, heartbeat, identity
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(f[i].id >> 8, 3u) << i;
    can::Decoded d;
    ASSERT_EQ(can::decode(f[3], d), can::DecodeStatus::Ok);
    EXPECT_EQ(d.message->id, can::kIdFloor);
    EXPECT_EQ(d.node, 2);
    EXPECT_EQ(d.values[can::floor_msg::floor], 3.0);
    EXPECT_DOUBLE_EQ(d.values[can::floor_msg::floor_confidence], 0.5);
    ASSERT_EQ(can::decode(f[6], d), can::DecodeStatus::Ok);
    EXPECT_EQ(d.message->id, can::kIdIdentity);
    EXPECT_EQ(d.values[can::identity::wearer_id], 7.0);
    EXPECT_EQ(d.values[can::identity::foot], 1.0);
    EXPECT_EQ(d.values[can::identity::config_source], 1.0);
    EXPECT_EQ(d.values[can::identity::node], 2.0);
    // The floor frame again only when the floor changes (or at the next second).
    o.t_us = 20000;
    EXPECT_EQ(s.on_output(o, can::HealthValues{}, f, can::Streamer::kMaxFramesPerOutput), 3u);
    o.t_us = 40000;
    o.floor = 4;
    ASSERT_EQ(s.on_output(o, can::HealthValues{}, f, can::Streamer::kMaxFramesPerOutput), 4u);
    EXPECT_EQ(f[3].id, can::node_id(can::kIdFloor, 2));
    // A command to node 0 is not for node 2; one to node 2 is.
    can::CommandValues c;
    c.command = can::Command::SetStreamMode;
    c.stream_mask = 0;
    c.sequence = 9;
    can::Frame cmd = can::encode_command(c);
    can::CommandValues got;
    EXPECT_FALSE(s.on_frame(cmd, got));
    cmd.id = can::node_id(can::kIdCommand, 2);
    EXPECT_TRUE(s.on_frame(cmd, got));
    EXPECT_EQ(s.stream_mask(), 0);
}
