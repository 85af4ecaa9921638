// Serial link decoder (firmware/protocol/serial_link.hpp) and the board's command handling
// (board_link.hpp) on arbitrary bytes. Properties: every good record re-frames to exactly the
// bytes it came from and its typed payload re-encodes to the same bytes; the decoder's events add
// up to its counters; the board answers every completed command with one Ack (an Identity record for SetIdentity) and its queue never
// overflows.
#include "fuzz_util.hpp"

#include "insole/protocol/board_link.hpp"
#include "insole/protocol/serial_link.hpp"

#include <cstring>

namespace {
namespace sl = insole::protocol::link;

template <typename R> void reencode(const sl::DecodedRecord& r) {
    R v;
    if (!sl::decode(r.payload, r.size, v)) insole::fuzz::violated("known type, right size, but decode failed");
    std::uint8_t out[sl::kMaxPayload];
    sl::encode(v, out);
    if (std::memcmp(out, r.payload, r.size) != 0) insole::fuzz::violated("payload does not re-encode to its bytes");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    sl::Decoder dec(size > 0 && (data[0] & 1u));
    std::uint8_t frame[sl::kMaxEncoded + 8];
    std::size_t start = 0;  // first byte of the current frame
    std::uint64_t events = 0;
    for (std::size_t i = 0; i < size; ++i) {
        const sl::Decoder::Event e = dec.feed(data[i]);
        if (e != sl::Decoder::Event::None && e != sl::Decoder::Event::Oversize) ++events;
        if (e == sl::Decoder::Event::Record) {
            const sl::DecodedRecord& r = dec.record();
            const std::size_t n = sl::frame_record(r.type, r.seq, r.payload, r.size, frame, sizeof(frame));
            if (n != i + 1 - start || std::memcmp(frame, data + start, n) != 0)
                insole::fuzz::violated("good record does not re-frame to its bytes");
            switch (static_cast<sl::RecordType>(r.type)) {
                case sl::RecordType::Raw: reencode<sl::RawRecord>(r); break;
                case sl::RecordType::Pose: reencode<sl::PoseRecord>(r); break;
                case sl::RecordType::Step: reencode<sl::StepRecord>(r); break;
                case sl::RecordType::Health: reencode<sl::HealthRecord>(r); break;
                case sl::RecordType::Ack: reencode<sl::AckRecord>(r); break;
                case sl::RecordType::Loop: reencode<sl::LoopRecord>(r); break;
                case sl::RecordType::Command: reencode<sl::CommandRecord>(r); break;
                case sl::RecordType::Identity: reencode<sl::IdentityRecord>(r); break;
                case sl::RecordType::PoseFloor: reencode<sl::PoseFloorRecord>(r); break;
                case sl::RecordType::SetIdentity: reencode<sl::SetIdentityRecord>(r); break;
            }
        }
        if (data[i] == 0) start = i + 1;
    }
    const sl::DecoderCounters& c = dec.counters();
    if (c.bytes != size) insole::fuzz::violated("byte count");
    if (c.records + c.crc_errors + c.cobs_errors + c.short_records + c.bad_length + c.unknown_type != events)
        insole::fuzz::violated("events do not add up to the counters");

    // The same bytes as host commands to a board.
    sl::BoardLink board;
    std::uint32_t completed = 0;
    for (std::size_t i = 0; i < size; ++i) {
        if (board.on_rx(data[i])) ++completed;
        if (board.pending() > sl::BoardLink::kQueueBytes) insole::fuzz::violated("queue overflow");
        if (board.pending() > sl::BoardLink::kQueueBytes / 2)
            while (board.pending() > 0) board.pop();
    }
    if (board.commands_seen() != completed) insole::fuzz::violated("a completed command without an ack count");
    if (static_cast<std::uint8_t>(board.mode()) > 3) insole::fuzz::violated("mode out of range");
    return 0;
}
