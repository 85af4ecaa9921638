#include "insole/protocol/candump.hpp"

#include <cstdio>
#include <sstream>

namespace insole::protocol {
namespace {

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

bool all_digits(std::string_view s) {
    if (s.empty()) return false;
    for (char c : s)
        if (c < '0' || c > '9') return false;
    return true;
}

bool fail(std::string& error, std::string msg) {
    error = std::move(msg);
    return false;
}

}  // namespace

bool parse_candump_line(std::string_view line, CandumpRecord& out, std::string& error) {
    out = CandumpRecord{};
    while (!line.empty() && (line.back() == '\r' || line.back() == '\n' || line.back() == ' ')) line.remove_suffix(1);
    if (line.empty() || line.front() != '(') return fail(error, "expected '(' and a timestamp");
    const auto close = line.find(')');
    if (close == std::string_view::npos) return fail(error, "unterminated timestamp");
    const std::string_view ts = line.substr(1, close - 1);
    const auto dot = ts.find('.');
    if (dot == std::string_view::npos || !all_digits(ts.substr(0, dot)) || !all_digits(ts.substr(dot + 1)) ||
        dot > 12 || ts.size() - dot - 1 > 9)
        return fail(error, "bad timestamp '" + std::string(ts) + "' (want seconds.fraction)");
    std::int64_t sec = 0, frac_us = 0;
    for (char c : ts.substr(0, dot)) sec = sec * 10 + (c - '0');
    const std::string_view frac = ts.substr(dot + 1);
    for (std::size_t i = 0; i < 6; ++i) frac_us = frac_us * 10 + (i < frac.size() ? frac[i] - '0' : 0);
    out.t_us = sec * 1000000 + frac_us;

    std::string_view rest = line.substr(close + 1);
    if (rest.empty() || rest.front() != ' ') return fail(error, "expected ' ' after the timestamp");
    rest.remove_prefix(1);
    const auto sp = rest.find(' ');
    if (sp == 0 || sp == std::string_view::npos) return fail(error, "expected an interface name and a frame");
    out.iface = std::string(rest.substr(0, sp));
    std::string_view fr = rest.substr(sp + 1);
    // Newer can-utils may append a direction flag (" R" / " T"); it carries nothing we need.
    const auto sp2 = fr.find(' ');
    if (sp2 != std::string_view::npos) {
        const std::string_view tail = fr.substr(sp2 + 1);
        if (tail != "R" && tail != "T") return fail(error, "unexpected text after the frame");
        fr = fr.substr(0, sp2);
    }
    const auto hash = fr.find('#');
    if (hash == std::string_view::npos) return fail(error, "expected ID#DATA");
    const std::string_view id = fr.substr(0, hash);
    if (id.size() != 3 && id.size() != 8)
        return fail(error, "CAN id '" + std::string(id) + "' must have 3 (standard) or 8 (extended) hex digits");
    std::uint32_t idv = 0;
    for (char c : id) {
        const int h = hex_value(c);
        if (h < 0) return fail(error, "CAN id '" + std::string(id) + "' is not hexadecimal");
        idv = idv * 16u + static_cast<std::uint32_t>(h);
    }
    auto& f = out.frame;
    f.extended = id.size() == 8;
    if ((!f.extended && idv > 0x7FFu) || idv > 0x1FFFFFFFu) return fail(error, "CAN id out of range");
    f.id = idv;
    std::string_view data = fr.substr(hash + 1);
    if (!data.empty() && data.front() == '#') return fail(error, "CAN FD frame (##) not supported");
    if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
        f.rtr = true;
        data.remove_prefix(1);
        if (data.size() > 1 || (data.size() == 1 && (data[0] < '0' || data[0] > '8')))
            return fail(error, "bad remote-frame length");
        f.dlc = data.empty() ? 0 : static_cast<std::uint8_t>(data[0] - '0');
        return true;
    }
    std::uint8_t n = 0;
    for (std::size_t i = 0; i < data.size();) {
        if (data[i] == '.') {
            ++i;
            continue;
        }
        if (i + 1 >= data.size()) return fail(error, "odd number of hex digits in the data");
        const int hi = hex_value(data[i]), lo = hex_value(data[i + 1]);
        if (hi < 0 || lo < 0) return fail(error, "data is not hexadecimal");
        if (n == 8) return fail(error, "more than 8 data bytes");
        f.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
        i += 2;
    }
    f.dlc = n;
    return true;
}

std::string format_candump_line(const can::Frame& frame, std::int64_t t_us, std::string_view iface) {
    char buf[96];
    int len = std::snprintf(buf, sizeof buf, "(%lld.%06lld) ", static_cast<long long>(t_us / 1000000),
                            static_cast<long long>(t_us % 1000000));
    std::string s(buf, static_cast<std::size_t>(len));
    s += iface;
    len = std::snprintf(buf, sizeof buf, frame.extended ? " %08X#" : " %03X#", static_cast<unsigned>(frame.id));
    s.append(buf, static_cast<std::size_t>(len));
    if (frame.rtr) {
        s += 'R';
        if (frame.dlc > 0) s += static_cast<char>('0' + (frame.dlc > 8 ? 8 : frame.dlc));
        return s;
    }
    for (std::uint8_t i = 0; i < frame.dlc && i < 8; ++i) {
        std::snprintf(buf, sizeof buf, "%02X", frame.data[i]);
        s += buf;
    }
    return s;
}

CandumpWriter::CandumpWriter(const std::string& path, std::string iface, std::int64_t epoch_us)
    : out_(path, std::ios::binary | std::ios::trunc), path_(path), iface_(std::move(iface)), epoch_us_(epoch_us) {
    if (!out_) throw CandumpError("cannot create candump log '" + path + "'");
    if (iface_.empty() || iface_.find(' ') != std::string::npos)
        throw CandumpError("bad interface name '" + iface_ + "'");
}

void CandumpWriter::write(const can::Frame& frame, std::int64_t t_us) {
    const std::int64_t t = t_us + epoch_us_;
    if (t < 0) throw CandumpError("negative timestamp in candump log '" + path_ + "'");
    out_ << format_candump_line(frame, t, iface_) << '\n';
    if (!out_) throw CandumpError("write failed on candump log '" + path_ + "'");
    ++frames_;
}

void CandumpWriter::close() {
    if (!out_.is_open()) return;
    out_.flush();
    const bool ok = static_cast<bool>(out_);
    out_.close();
    if (!ok) throw CandumpError("write failed on candump log '" + path_ + "'");
}

CandumpWriter::~CandumpWriter() {
    if (out_.is_open()) out_.close();
}

CandumpReader::CandumpReader(const std::string& path)
    : in_(std::make_unique<std::ifstream>(path, std::ios::binary)) {
    if (!*in_) throw CandumpError("cannot open candump log '" + path + "'");
}

CandumpReader CandumpReader::from_text(std::string text) {
    return CandumpReader(std::make_unique<std::istringstream>(std::move(text)));
}

bool CandumpReader::next(CandumpRecord& rec) {
    std::string line, error;
    while (std::getline(*in_, line)) {
        ++line_;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines are harmless
        if (!parse_candump_line(line, rec, error)) {
            ++malformed_;
            if (issues_.size() < kMaxIssues) issues_.push_back({line_, error});
            continue;
        }
        rec.line = line_;
        ++records_;
        if (can::find_message(rec.frame.id, rec.frame.extended) == nullptr) ++unknown_id_;
        return true;
    }
    return false;
}

}  // namespace insole::protocol
