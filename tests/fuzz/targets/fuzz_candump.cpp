// candump line parser, line by line, and the streaming CandumpReader on the same bytes (from
// memory: the same line loop as on a file).
// Property: a parsed line formats back to a line that parses to the same record.
#include "fuzz_util.hpp"

#include "insole/protocol/candump.hpp"

#include <cstring>
#include <string_view>

namespace {
bool same(const insole::protocol::CandumpRecord& a, const insole::protocol::CandumpRecord& b) {
    const auto& x = a.frame;
    const auto& y = b.frame;
    return a.t_us == b.t_us && a.iface == b.iface && x.id == y.id && x.extended == y.extended &&
           x.rtr == y.rtr && x.dlc == y.dlc && (x.rtr || std::memcmp(x.data, y.data, x.dlc) == 0);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole::protocol;
    const std::string_view all(reinterpret_cast<const char*>(data), size);
    std::size_t start = 0;
    while (start <= all.size()) {
        std::size_t end = all.find('\n', start);
        if (end == std::string_view::npos) end = all.size();
        CandumpRecord rec, again;
        std::string error;
        if (parse_candump_line(all.substr(start, end - start), rec, error)) {
            if (rec.frame.dlc > 8) insole::fuzz::violated("dlc > 8");
            const std::string line = format_candump_line(rec.frame, rec.t_us, rec.iface);
            if (!parse_candump_line(line, again, error)) insole::fuzz::violated("formatted line does not parse");
            if (!same(rec, again)) insole::fuzz::violated("format/parse round trip");
        } else if (error.empty()) {
            insole::fuzz::violated("rejected without a reason");
        }
        start = end + 1;
    }
    CandumpReader reader = CandumpReader::from_text(std::string(all));
    CandumpRecord rec;
    std::size_t n = 0;
    while (reader.next(rec)) ++n;
    if (n != reader.records() || reader.issues().size() > CandumpReader::kMaxIssues)
        insole::fuzz::violated("reader counters");
    return 0;
}
