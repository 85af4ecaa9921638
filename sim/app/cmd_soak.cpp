#include "cli.hpp"
#include "commands.hpp"
#include "pipeline.hpp"

#include "insole/nav/navigator.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <unistd.h>
#include <vector>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole soak (--hours H | --minutes M) [--scenario NAME] [--seed N] [--check-every N]
                  [--float | --double] [--rows R]

Long simulated walk through the full pipeline (raw 8-IMU frames -> recording decode -> fusion ->
navigator), one navigator for the whole run. The walk is generated in chunks so memory stays
bounded: chunk k is SCENARIO simulated with seed N + k, decoded from memory, its clock continued
from the previous chunk. Checked throughout:
  - every N frames: the covariance P is symmetric (max |P - P^T| relative to max |P_ii|) and
    positive definite (a Cholesky LLT of P succeeds);
  - every output: pose, velocity, attitude and variances finite (no NaN, no infinity);
  - per chunk: the resident set size (/proc/self/statm): its median over the last quarter of the
    chunks within 1 MB of the first quarter's and its maximum within 4 MB of chunk 0 (no leak);
    the pipeline throughput in frames per second of this thread's CPU time (so that a loaded
    machine does not fake a slowdown): the last quarter's median at least 0.7x the first's,
    judged only when each quarter has at least 8 chunks (a run of 32 chunks or more: about
    53 min of figure8); a shorter run prints it only, because on a loaded 2-core machine single
    chunks vary 2x even in CPU time. Wall-clock frames/s are printed too.
Prints a table (R rows spread over the run) and a verdict; exits 1 on any violation.

  --hours H         simulated walking time (e.g. 8), or
  --minutes M       the same in minutes (e.g. 10)
  --scenario NAME   the chunk's scenario (default figure8: two 8 m circles, 100 s, 2 MB a chunk)
  --seed N          seed of chunk 0 (default 1)
  --check-every N   frames between covariance checks (default 400, 1 s)
  --float           run the core in single precision (symmetry bound 1e-4)
  --double          double precision (default; symmetry bound 1e-9)
  --rows R          table rows (default 24)
)";

std::uint64_t rss_bytes() {
    std::FILE* f = std::fopen("/proc/self/statm", "r");
    if (!f) return 0;
    unsigned long long size = 0, resident = 0;
    const int n = std::fscanf(f, "%llu %llu", &size, &resident);
    std::fclose(f);
    if (n != 2) return 0;
    return resident * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

struct ChunkRow {
    std::uint64_t chunk = 0, frames = 0, steps = 0, checks = 0, llt_fail = 0, nonfinite = 0;
    double end_h = 0.0, fps = 0.0, wall_fps = 0.0, rss_mb = 0.0, max_asym = 0.0, min_eig_proxy = 0.0;
};

double thread_cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

template <typename S> bool output_finite(const nav::NavOutput<S>& o) {
    return o.pos.allFinite() && o.vel.allFinite() && o.q.coeffs().allFinite() && o.euler.allFinite() &&
           o.p_diag.allFinite() && std::isfinite(static_cast<double>(o.distance));
}

template <typename S> int soak(double hours, const std::string& scenario_name, std::uint64_t seed0,
                               std::uint64_t check_every, std::uint64_t rows) {
    const world::Scenario scenario = world::load_scenario(scenario_name);
    const world::Board board = world::load_board(world::kDefaultBoard);
    const std::string scratch = scratch_recording_path("soak");
    const double asym_bound = sizeof(S) == sizeof(float) ? 1e-4 : 1e-9;
    const double target_s = hours * 3600.0;

    std::unique_ptr<nav::Navigator<S>> navigator;
    std::vector<ChunkRow> chunks;
    std::int64_t t_offset_us = 0, last_t_us = 0;
    std::uint64_t since_check = 0, total_frames = 0, total_checks = 0, total_llt_fail = 0, total_nonfinite = 0;
    double worst_asym = 0.0;
    double rss_first = 0.0, rss_max = 0.0;
    const auto wall0 = std::chrono::steady_clock::now();
    double sim_wall = 0.0, pipe_wall = 0.0;

    std::vector<std::uint8_t> bytes;  // one chunk's recording; its buffer is reused
    // Chunk after chunk until the pipeline's callback has moved last_t_us past the target (a
    // condition on a variable the loop body changes only through that callback).
    for (std::uint64_t k = 0;; ++k) {
        if (static_cast<double>(last_t_us) * 1e-6 >= target_s) break;
        const auto s0 = std::chrono::steady_clock::now();
        simulate_to_memory(scenario, board, seed0 + k, scratch, bytes);
        const auto s1 = std::chrono::steady_clock::now();
        const double cpu0 = thread_cpu_s();
        const std::string name = scenario_name + " chunk " + std::to_string(k);
        if (!navigator) {
            recording::RecordingReader probe(bytes.data(), bytes.size(), name);
            navigator = std::make_unique<nav::Navigator<S>>(nav::NavConfig{}, probe.info().nominal_rate_hz);
        }
        ChunkRow row;
        row.chunk = k;
        std::uint32_t step_count = 0;
        recording::ReadReport report;
        const PipelineCounts n = run_pipeline<S>(bytes, name, *navigator, t_offset_us, report, [&](const nav::NavOutput<S>& o) {
            last_t_us = o.t_us;
            step_count = o.step_count;
            if (!output_finite(o)) ++row.nonfinite;
            if (++since_check >= check_every) {
                since_check = 0;
                ++row.checks;
                const auto& P = navigator->filter().P();
                const Eigen::Matrix<double, 15, 15> Pd = P.template cast<double>();
                const double scale = Pd.diagonal().cwiseAbs().maxCoeff();
                const double asym = scale > 0.0 ? (Pd - Pd.transpose()).cwiseAbs().maxCoeff() / scale : 0.0;
                row.max_asym = std::max(row.max_asym, asym);
                const Eigen::LLT<Eigen::Matrix<S, 15, 15>> llt(P);
                if (llt.info() != Eigen::Success || !Pd.allFinite()) {
                    ++row.llt_fail;
                } else {
                    // Smallest pivot of the factor, squared: a lower bound proxy of P's conditioning.
                    const double piv = static_cast<double>(llt.matrixLLT().diagonal().cwiseAbs().minCoeff());
                    row.min_eig_proxy = row.checks == 1 ? piv * piv : std::min(row.min_eig_proxy, piv * piv);
                }
            }
        });
        const double cpu_s = thread_cpu_s() - cpu0;
        const auto s2 = std::chrono::steady_clock::now();
        if (n.outputs == 0) throw std::runtime_error("insole soak: " + name + ": no navigator output");
        t_offset_us = last_t_us + 2500;
        row.frames = n.frames;
        row.steps = step_count;
        row.end_h = static_cast<double>(last_t_us) * 1e-6 / 3600.0;
        const double pipe_s = std::chrono::duration<double>(s2 - s1).count();
        row.fps = static_cast<double>(n.frames) / cpu_s;
        row.wall_fps = static_cast<double>(n.frames) / pipe_s;
        row.rss_mb = static_cast<double>(rss_bytes()) / 1e6;
        if (k == 0) rss_first = row.rss_mb;
        rss_max = std::max(rss_max, row.rss_mb);
        sim_wall += std::chrono::duration<double>(s1 - s0).count();
        pipe_wall += pipe_s;
        total_frames += n.frames;
        total_checks += row.checks;
        total_llt_fail += row.llt_fail;
        total_nonfinite += row.nonfinite;
        worst_asym = std::max(worst_asym, row.max_asym);
        chunks.push_back(row);
    }

    // Throughput and RSS: medians of the first and of the last quarter of the chunks.
    const std::size_t q = std::max<std::size_t>(1, chunks.size() / 4);
    const auto median_of = [&](std::size_t from, std::size_t to, double ChunkRow::*field) {
        std::vector<double> v;
        for (std::size_t i = from; i < to; ++i) v.push_back(chunks[i].*field);
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    const std::size_t last_q = chunks.size() - q;
    const double fps_first = median_of(0, q, &ChunkRow::fps), fps_last = median_of(last_q, chunks.size(), &ChunkRow::fps);
    const double rss_q1 = median_of(0, q, &ChunkRow::rss_mb), rss_q4 = median_of(last_q, chunks.size(), &ChunkRow::rss_mb);
    double fps_min = chunks[0].fps, fps_max = chunks[0].fps;
    for (const auto& c : chunks) {
        fps_min = std::min(fps_min, c.fps);
        fps_max = std::max(fps_max, c.fps);
    }

    std::printf("soak: %s chunks (seed %llu + k), %s, covariance checked every %llu frames\n", scenario_name.c_str(),
                static_cast<unsigned long long>(seed0), sizeof(S) == sizeof(float) ? "float" : "double",
                static_cast<unsigned long long>(check_every));
    std::printf("%6s %8s %9s %7s %7s %6s %8s %10s %10s %9s %9s %8s\n", "chunk", "walk_h", "frames", "steps", "checks",
                "llt!", "nonfin", "max_asym", "min_piv2", "cpu_fps", "wall_fps", "rss_MB");
    const std::size_t stride = std::max<std::size_t>(1, (chunks.size() + rows - 1) / std::max<std::uint64_t>(rows, 1));
    for (std::size_t i = 0; i < chunks.size(); ++i) {
        if (i % stride != 0 && i + 1 != chunks.size()) continue;
        const ChunkRow& c = chunks[i];
        std::printf("%6llu %8.3f %9llu %7llu %7llu %6llu %8llu %10.2e %10.2e %9.0f %9.0f %8.1f\n",
                    static_cast<unsigned long long>(c.chunk), c.end_h, static_cast<unsigned long long>(c.frames),
                    static_cast<unsigned long long>(c.steps), static_cast<unsigned long long>(c.checks),
                    static_cast<unsigned long long>(c.llt_fail), static_cast<unsigned long long>(c.nonfinite),
                    c.max_asym, c.min_eig_proxy, c.fps, c.wall_fps, c.rss_mb);
    }
    const auto& h = navigator->health();
    const double rss_growth = rss_max - rss_first;
    const bool ok_llt = total_llt_fail == 0, ok_nan = total_nonfinite == 0, ok_sym = worst_asym <= asym_bound,
               ok_rss = rss_growth <= 4.0 && rss_q4 - rss_q1 <= 1.0;
    // A median over fewer chunks is one noisy chunk away from a false slowdown.
    constexpr std::size_t kMinChunksPerQuarter = 8;
    const bool judge_fps = q >= kMinChunksPerQuarter;
    const bool ok_fps = !judge_fps || fps_last >= 0.7 * fps_first;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::printf("covariance: %llu Cholesky checks, %llu failed; max asymmetry %.2e (bound %.0e)%s\n",
                static_cast<unsigned long long>(total_checks), static_cast<unsigned long long>(total_llt_fail),
                worst_asym, asym_bound, ok_llt && ok_sym ? "" : "  VIOLATION");
    std::printf("outputs: %llu non-finite%s\n", static_cast<unsigned long long>(total_nonfinite), ok_nan ? "" : "  VIOLATION");
    std::printf("memory: RSS %.1f MB after chunk 0, max %.1f MB (growth %.2f MB, bound 4); median first quarter "
                "%.1f, last quarter %.1f MB (bound +1)%s\n",
                rss_first, rss_max, rss_growth, rss_q1, rss_q4, ok_rss ? "" : "  VIOLATION");
    std::printf("throughput (pipeline only, frames per CPU second): min %.0f, max %.0f; median first quarter %.0f, "
                "last quarter %.0f (%.2fx, bound 0.7x)",
                fps_min, fps_max, fps_first, fps_last, fps_last / fps_first);
    if (!judge_fps)
        std::printf("; not judged: fewer than %zu chunks a quarter\n", kMinChunksPerQuarter);
    else
        std::printf("%s\n", ok_fps ? "" : "  VIOLATION");
    std::printf("health: zupt %u, clamped floor %u ceiling %u, rejected %u, time gaps %u, reversals %u, "
                "heading updates %u\n",
                h.zupt_updates, h.variance_clamped_floor, h.variance_clamped_ceiling,
                h.updates_rejected_negative_variance, h.time_gaps, h.time_reversals, h.heading_updates);
    const bool ok = ok_llt && ok_nan && ok_sym && ok_rss && ok_fps;
    std::printf("verdict: %s\n", ok ? "PASS" : "FAIL");
    std::fprintf(stderr,
                 "insole soak: %s: %.2f h walked in %zu chunks, %llu frames, %llu steps, %llu checks; %s; wall %.0f s "
                 "(simulate %.0f s, pipeline %.0f s)\n",
                 ok ? "PASS" : "FAIL", static_cast<double>(last_t_us) * 1e-6 / 3600.0, chunks.size(),
                 static_cast<unsigned long long>(total_frames), static_cast<unsigned long long>(chunks.back().steps),
                 static_cast<unsigned long long>(total_checks), ok ? "no violation" : "VIOLATION", wall, sim_wall,
                 pipe_wall);
    return ok ? cli::kExitOk : cli::kExitFailure;
}

}  // namespace

int run_soak(const Args& argv) {
    const cli::ParsedArgs args = cli::parse_args(argv, {{"--hours", true},
                                                        {"--minutes", true},
                                                        {"--scenario", true},
                                                        {"--seed", true},
                                                        {"--check-every", true},
                                                        {"--rows", true},
                                                        {"--float", false},
                                                        {"--double", false}});
    if (args.help) {
        std::fputs(kHelp, stdout);
        return cli::kExitOk;
    }
    cli::expect_positionals(args, 0, "");
    const auto hours_s = args.value("--hours"), minutes_s = args.value("--minutes");
    if (static_cast<bool>(hours_s) == static_cast<bool>(minutes_s))
        throw cli::UsageError("give exactly one of --hours H and --minutes M");
    const std::string& v = hours_s ? *hours_s : *minutes_s;
    char* end = nullptr;
    const double amount = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(amount > 0.0) || amount > (hours_s ? 1000.0 : 60000.0))
        throw cli::UsageError(std::string(hours_s ? "--hours" : "--minutes") + " must be a positive number, got '" + v + "'");
    const double hours = hours_s ? amount : amount / 60.0;
    if (args.flag("--float") && args.flag("--double")) throw cli::UsageError("--float and --double exclude each other");
    const std::uint64_t check_every = args.count("--check-every", 400);
    const std::uint64_t rows = args.count("--rows", 24);
    if (check_every < 1) throw cli::UsageError("--check-every must be at least 1");
    if (rows < 1) throw cli::UsageError("--rows must be at least 1");
    const std::string scenario = args.value("--scenario").value_or("figure8");
    const std::uint64_t seed = args.count("--seed", 1);
    return args.flag("--float") ? soak<float>(hours, scenario, seed, check_every, rows)
                                : soak<double>(hours, scenario, seed, check_every, rows);
}

}  // namespace insole::cli
