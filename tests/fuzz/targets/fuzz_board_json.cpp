// Board JSON parser (sim/world parse_board_text: what load_board runs on the file's text) and the
// INSOLE_INFO "board" decode config (fusion_config_from_info) on the same text: only WorldError
// may escape.
#include "fuzz_util.hpp"

#include "insole/world/board.hpp"
#include "insole/world/error.hpp"

#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole::world;
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const Board b = parse_board_text(text, "fuzz_board.json");
        // What a raw recording's INSOLE_INFO carries must decode again.
        (void)fusion_config_from_info(board_info_json(b), "fuzz");
    } catch (const WorldError&) {
    }
    const auto j = nlohmann::json::parse(text, nullptr, false);
    if (!j.is_discarded()) {
        try {
            (void)fusion_config_from_info(j, "fuzz");
        } catch (const WorldError&) {
        }
    }
    return 0;
}
