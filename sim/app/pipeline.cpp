#include "pipeline.hpp"

#include "insole/world/simulate.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

namespace insole::app {

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw std::runtime_error(path + ": cannot open for reading");
    const std::streamoff size = in.tellg();
    if (size < 0) throw std::runtime_error(path + ": cannot determine the file size");
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
    in.seekg(0);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) throw std::runtime_error(path + ": read error");
    return bytes;
}

std::string scratch_recording_path(const char* tag) {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/insole-" + tag + "-" + std::to_string(::getpid()) + ".lcm";
}

std::vector<std::uint8_t> simulate_to_memory(const world::Scenario& scenario, const world::Board& board,
                                             std::uint64_t seed, const std::string& scratch_path) {
    world::SimOptions opt;
    opt.seed = seed;
    opt.recording_path = scratch_path;
    world::simulate(scenario, board, opt);
    std::vector<std::uint8_t> bytes = read_file_bytes(scratch_path);
    std::remove(scratch_path.c_str());
    return bytes;
}

}  // namespace insole::app
