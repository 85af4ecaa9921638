// The canonical recording reader, fed the input from memory (the same EventLogReader code as a
// file, without the file I/O per input): framing (EventLogReader), LCM decode
// of every message type, validation, and what `insole replay` does with the INSOLE_INFO json
// (the "noise" overlay and the raw-frame "board" decode config). Only the documented error types
// may escape; anything else (another exception, a sanitizer report) is a finding.
#include "fuzz_util.hpp"

#include "config_json.hpp"
#include "insole/recording/error.hpp"
#include "insole/recording/recording.hpp"
#include "insole/world/board.hpp"
#include "insole/world/error.hpp"

#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole;
    try {
        recording::RecordingReader reader(data, size, "fuzz.lcm");
        recording::Record rec;
        std::uint64_t handed_out = 0;
        while (reader.next(rec)) ++handed_out;
        const auto& r = reader.report();
        if (r.valid_bytes > size) fuzz::violated("valid_bytes beyond the file size");
        if (handed_out != r.samples_accepted + r.raw_frames_accepted) fuzz::violated("accepted count");
        if (r.problems.size() > recording::ReadReport::kMaxProblems) fuzz::violated("problems not capped");
        if (r.damage.empty() && r.valid_bytes != size) fuzz::violated("no damage but not all bytes valid");

        nav::NavConfig cfg;
        try {
            config::apply_recording_noise(reader.info().json, "fuzz", cfg);
        } catch (const config::ConfigError&) {
        }
        const auto j = nlohmann::json::parse(reader.info().json, nullptr, false);
        if (j.is_object() && j.contains("board")) {
            try {
                (void)world::fusion_config_from_info(j.at("board"), "fuzz");
            } catch (const world::WorldError&) {
            }
        }
    } catch (const recording::RecordingError&) {
    }
    return 0;
}
