// The board's config sector: the wearer identity and CAN node id (docs/protocol.md#config-sector)
// in one 48-byte block at the start of a hal::FlashSector:
//   magic "ICFG" u32 | version u16 (1) | length u16 (36) | wearer_id u16 | foot u8 | can_node u8 |
//   name[32] (NUL-padded) | crc16 u16 (CRC-16/CCITT-FALSE over the 44 bytes before it) | 0xFFFF
// load(): an erased sector gives the defaults (unknown wearer) as Blank; a bad magic, version,
// length, CRC or field gives the defaults as Corrupt. Never a crash: the caller reports which.
// save(): erase, program, read back; false when any step fails (the identity is then not kept).
// No heap, no exceptions.
#pragma once

#include "hal/flash.hpp"
#include "insole/protocol/board_link.hpp"

#include <cstddef>
#include <cstdint>

namespace insole::app {

class ConfigStore final : public protocol::link::IdentityStore {
public:
    static constexpr std::uint32_t kMagic = 0x47464349u;  // "ICFG" little-endian
    static constexpr std::uint16_t kVersion = 1;
    static constexpr std::uint16_t kBodyBytes = 36;  // wearer_id .. name
    static constexpr std::size_t kBlockBytes = 48;
    static constexpr std::size_t kCrcAt = 44;

    explicit ConfigStore(hal::FlashSector& flash) : flash_(flash) {}

    // The identity in the sector (defaults unless source == Flash).
    protocol::link::ConfigSource load(protocol::link::BoardIdentity& out) {
        namespace sl = protocol::link;
        out = sl::BoardIdentity{};
        std::uint8_t b[kBlockBytes];
        if (flash_.read(0, b, kBlockBytes) != hal::Status::Ok) return sl::ConfigSource::Corrupt;
        bool blank = true;
        for (std::uint8_t v : b) blank = blank && v == 0xFF;
        if (blank) return sl::ConfigSource::Blank;
        if (u32(b) != kMagic || u16(b + 4) != kVersion || u16(b + 6) != kBodyBytes) return sl::ConfigSource::Corrupt;
        if (sl::crc16(b, kCrcAt) != u16(b + kCrcAt)) return sl::ConfigSource::Corrupt;
        sl::SetIdentityRecord r;
        r.wearer_id = u16(b + 8);
        r.foot = b[10];
        r.can_node = b[11];
        std::size_t len = 0;
        while (len < 32 && b[12 + len] != 0) ++len;
        r.name_length = static_cast<std::uint8_t>(len);
        for (std::size_t i = 0; i < 32; ++i) r.name[i] = static_cast<char>(b[12 + i]);
        sl::BoardIdentity id;
        if (sl::check_identity(r, id) != sl::IdentityStatus::Ok) return sl::ConfigSource::Corrupt;
        out = id;
        return sl::ConfigSource::Flash;
    }

    bool save(const protocol::link::BoardIdentity& id) override {
        std::uint8_t b[kBlockBytes];
        encode(id, b);
        if (flash_.erase() != hal::Status::Ok) return false;
        if (flash_.program(0, b, kBlockBytes) != hal::Status::Ok) return false;
        std::uint8_t back[kBlockBytes];
        if (flash_.read(0, back, kBlockBytes) != hal::Status::Ok) return false;
        for (std::size_t i = 0; i < kBlockBytes; ++i)
            if (back[i] != b[i]) return false;
        return true;
    }

    static void encode(const protocol::link::BoardIdentity& id, std::uint8_t* b) {
        for (std::size_t i = 0; i < kBlockBytes; ++i) b[i] = 0xFF;
        put32(b, kMagic);
        put16(b + 4, kVersion);
        put16(b + 6, kBodyBytes);
        put16(b + 8, id.wearer.id);
        b[10] = static_cast<std::uint8_t>(id.wearer.foot);
        b[11] = id.can_node;
        for (std::size_t i = 0; i < 32; ++i) b[12 + i] = static_cast<std::uint8_t>(id.wearer.name[i]);
        put16(b + kCrcAt, protocol::link::crc16(b, kCrcAt));
    }

private:
    static std::uint16_t u16(const std::uint8_t* p) {
        return static_cast<std::uint16_t>(p[0] | (static_cast<std::uint16_t>(p[1]) << 8));
    }
    static std::uint32_t u32(const std::uint8_t* p) {
        return static_cast<std::uint32_t>(u16(p)) | (static_cast<std::uint32_t>(u16(p + 2)) << 16);
    }
    static void put16(std::uint8_t* p, std::uint16_t v) {
        p[0] = static_cast<std::uint8_t>(v);
        p[1] = static_cast<std::uint8_t>(v >> 8);
    }
    static void put32(std::uint8_t* p, std::uint32_t v) {
        put16(p, static_cast<std::uint16_t>(v));
        put16(p + 2, static_cast<std::uint16_t>(v >> 16));
    }

    hal::FlashSector& flash_;
};

}  // namespace insole::app
