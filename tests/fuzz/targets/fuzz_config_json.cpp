// NavConfig JSON (sim/app/config_json.cpp): the --config reader (apply_config_text, what
// apply_config_file runs on the file's text) and the recording "noise" overlay. Only ConfigError may escape; an accepted config survives to_json -> apply_json.
#include "fuzz_util.hpp"

#include "config_json.hpp"

#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace insole;
    const std::string text(reinterpret_cast<const char*>(data), size);
    nav::NavConfig cfg;
    try {
        config::apply_config_text(text, "fuzz_config.json", cfg);
        nav::NavConfig again;
        config::apply_json(config::to_json(cfg), "round trip", again);
        if (config::to_json(again) != config::to_json(cfg)) fuzz::violated("to_json/apply_json round trip");
    } catch (const config::ConfigError&) {
    }
    nav::NavConfig noise;
    try {
        config::apply_recording_noise(text, "fuzz", noise);
    } catch (const config::ConfigError&) {
    }
    return 0;
}
