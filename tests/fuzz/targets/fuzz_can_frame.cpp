// CAN frame decoder: 2 bytes id, 1 byte flags (bit0 extended, bit1 rtr, bits 4..7 dlc 0..15),
// then up to 8 data bytes. Properties: a decoded frame's id is its message's id at the decoded
// node (docs/protocol.md#can-node), a decoded value re-encodes to the same raw bits, the
// decoder's counters add up, decode_command agrees with decode.
#include "fuzz_util.hpp"

#include "insole/protocol/can.hpp"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole::protocol::can;
    if (size < 3) return 0;
    Frame f;
    f.extended = (data[2] & 1u) != 0;
    f.rtr = (data[2] & 2u) != 0;
    f.dlc = static_cast<std::uint8_t>(data[2] >> 4);
    f.id = (static_cast<std::uint32_t>(data[0]) << 8 | data[1]) & (f.extended ? 0xFFFFu : 0x7FFu);
    for (std::size_t i = 0; i < 8 && 3 + i < size; ++i) f.data[i] = data[3 + i];

    Decoder dec;
    Decoded d;
    const DecodeStatus st = dec.decode(f, d);
    const auto& c = dec.counters();
    if (c.ok + c.unknown_id + c.bad_dlc + c.rtr != 1) insole::fuzz::violated("counters");
    if (st == DecodeStatus::Ok) {
        if (d.message == nullptr) insole::fuzz::violated("message");
        std::uint32_t base = 0;
        std::uint8_t node = 0;
        const bool noded = split_id(f.id, base, node);
        if (!noded) insole::fuzz::violated("decoded an id outside the node scheme");
        if (base != d.message->id || node != d.node || node_id(d.message->id, d.node) != f.id)
            insole::fuzz::violated("message id and node do not give the frame's id");
        for (std::uint8_t i = 0; i < d.message->signal_count; ++i) {
            const SignalDef& sig = d.message->signals[i];
            const double v = d.values[i];
            if (!std::isfinite(v)) insole::fuzz::violated("decoded value not finite");
            // The DBC range can be narrower than the raw bits (command 0..3 in 8 bits): the
            // encoder saturates there, so only in-range values must round-trip exactly.
            if (v < sig.minimum - 1e-9 || v > sig.maximum + 1e-9) continue;
            std::uint8_t buf[8] = {};
            if (encode_signal(buf, sig, v) != EncodeStatus::Ok) insole::fuzz::violated("re-encode status");
            if (get_raw(buf, sig) != get_raw(f.data, sig)) insole::fuzz::violated("re-encode raw bits");
        }
    } else if (d.message != nullptr) {
        insole::fuzz::violated("message set on a rejected frame");
    }
    CommandValues cv;
    if (decode_command(f, cv) && (st != DecodeStatus::Ok || d.message->id != kIdCommand || d.node != 0))
        insole::fuzz::violated("decode_command accepted a frame decode rejects");
    return 0;
}
