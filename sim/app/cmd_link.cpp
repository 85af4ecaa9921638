// `insole link`: configure a board over its serial link (docs/protocol.md#serial-identity).
//   set-identity: wearer id, display name, foot and CAN node, kept in the board's config sector.
//   show-identity: the identity the board has in force and where it came from.
#include "cli.hpp"
#include "commands.hpp"
#include "lcm_publisher.hpp"
#include "serial_host.hpp"

#include <csignal>
#include <cstdio>
#include <cstring>

namespace insole::cli {
namespace {

const char kHelp[] = R"(usage: insole link set-identity --serial DEV --wearer ID[:NAME] [--foot F] [--can-node N]
                         [--baud N] [--timeout S] [--max-wait S]
       insole link clear-identity --serial DEV [--baud N] [--timeout S]
       insole link show-identity --serial DEV [--baud N] [--timeout S]

Configure the board's identity over its serial link (docs/protocol.md#serial-identity). The board
checks every field, writes a good one to its flash config sector and answers with the identity
now in force; a refused field is named (wearer_id, foot, name, can_node) and nothing changes.
Its pose / step / health then carry that identity: `insole live --serial DEV --forward-pose`
publishes on INSOLE_POSE/<id>/<L|R|U> and `insole can2lcm` maps the CAN node to the wearer.

  --serial DEV     tty of the board; --baud N line rate (default 921600)
  --wearer ID[:NAME]  wearer id 1..65535, display name UTF-8 of at most 31 bytes
  --foot F         left, right or unknown (default unknown)
  --can-node N     CAN node id 0..6 (default: 1 for a left foot, 2 for a right, 0 otherwise;
                   0 keeps the original frame ids, docs/protocol.md#can-node)
  --timeout S      how long to wait for the board's answer (default 5)
  --max-wait S     how long to wait for DEV to appear (default 5)
  --unchecked      send the fields without the host's own checks (to test the board's);
                   --foot may then be a number and --wearer's id any 0..65535
Exit 0 when the board accepted (or showed) the identity, 1 when it refused or did not answer.
)";

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_link_stop(int) { g_stop = 1; }

std::string describe(const sl::IdentityRecord& rec) {
    const sl::SetIdentityRecord& r = rec.fields;
    char b[200];
    std::snprintf(b, sizeof b, "wearer %u '%.*s' foot %c, CAN node %u (%s)", static_cast<unsigned>(r.wearer_id),
                  static_cast<int>(r.name_length <= 31 ? r.name_length : 0), r.name,
                  protocol::foot_letter(static_cast<protocol::Foot>(r.foot <= 2 ? r.foot : 0)),
                  static_cast<unsigned>(r.can_node), sl::config_source_text(rec.source));
    return b;
}

sl::SetIdentityRecord unchecked_record(const ParsedArgs& args) {
    sl::SetIdentityRecord r;
    const std::string wearer = args.value("--wearer").value_or("0");
    const std::size_t colon = wearer.find(':');
    r.wearer_id = static_cast<std::uint16_t>(std::stoul(wearer.substr(0, colon)));
    if (colon != std::string::npos) {
        const std::string name = wearer.substr(colon + 1);
        r.name_length = static_cast<std::uint8_t>(name.size() > 255 ? 255 : name.size());
        std::memcpy(r.name, name.data(), name.size() < sizeof r.name ? name.size() : sizeof r.name);
    }
    const std::string foot = args.value("--foot").value_or("unknown");
    if (!foot.empty() && foot[0] >= '0' && foot[0] <= '9') r.foot = static_cast<std::uint8_t>(std::stoul(foot));
    else r.foot = static_cast<std::uint8_t>(parse_foot(foot));
    r.can_node = static_cast<std::uint8_t>(args.count("--can-node", 0));
    return r;
}

}  // namespace

int run_link(const Args& argv) {
    if (argv.empty() || argv[0] == "--help" || argv[0] == "-h") {
        std::fputs(kHelp, argv.empty() ? stderr : stdout);
        return argv.empty() ? kExitUsage : kExitOk;
    }
    const std::string sub = argv[0];
    if (sub != "set-identity" && sub != "clear-identity" && sub != "show-identity")
        throw UsageError("unknown link command '" + sub + "' (set-identity, clear-identity, show-identity)");
    const ParsedArgs args = parse_args(Args(argv.begin() + 1, argv.end()),
                                       {{"--serial", true}, {"--baud", true}, {"--wearer", true}, {"--foot", true},
                                        {"--can-node", true}, {"--timeout", true}, {"--max-wait", true},
                                        {"--unchecked", false}});
    if (args.help) {
        std::fputs(kHelp, stdout);
        return kExitOk;
    }
    expect_positionals(args, 0, "");
    SerialOptions so;
    so.tool = "insole link";
    so.device = args.required("--serial");
    so.baud = static_cast<unsigned>(args.count("--baud", 921600));
    if (!hal::linux_serial::SerialPort::supported_baud(so.baud))
        throw UsageError("--baud " + std::to_string(so.baud) + " is not a termios rate (e.g. 115200, 921600)");
    so.max_wait_s = args.number("--max-wait", 5.0);
    const double timeout = args.number("--timeout", 5.0);
    if (!(timeout > 0.0)) throw UsageError("--timeout must be > 0");

    sl::SetIdentityRecord rec;
    if (sub == "set-identity") {
        if (!args.value("--wearer")) throw UsageError("set-identity needs --wearer ID[:NAME]");
        if (args.flag("--unchecked")) {
            rec = unchecked_record(args);
        } else {
            sl::BoardIdentity b;
            b.wearer = parse_wearer(*args.value("--wearer"), args.value("--foot").value_or("unknown"));
            const std::uint64_t node = args.count("--can-node", b.wearer.foot == protocol::Foot::Left    ? 1
                                                                : b.wearer.foot == protocol::Foot::Right ? 2
                                                                                                         : 0);
            if (node > sl::kMaxCanNode) throw UsageError("--can-node " + std::to_string(node) + ": must be 0..6");
            b.can_node = static_cast<std::uint8_t>(node);
            rec = sl::set_identity_record(b);
        }
    } else {
        for (const char* o : {"--wearer", "--foot", "--can-node", "--unchecked"})
            if (args.value(o) || args.flag(o)) throw UsageError(std::string(o) + " belongs to set-identity");
    }
    // show-identity starts the pose stream (the board answers the stream command with its
    // identity); the others keep the stream off.
    so.mode = sub == "show-identity" ? sl::StreamMode::Pose : sl::StreamMode::Off;

    g_stop = 0;
    std::signal(SIGINT, on_link_stop);
    SerialHost host(so);
    if (!host.connect(&g_stop)) throw std::runtime_error(so.device + ": " + host.error());
    int rc = kExitFailure;
    if (sub == "show-identity") {
        const auto none = [](const sl::DecodedRecord&) {};
        for (int i = 0; i < static_cast<int>(timeout * 20) && !host.counts().have_identity && !g_stop; ++i)
            if (!host.poll(50, none)) break;
        if (host.counts().have_identity) {
            std::fprintf(stdout, "%s\n", describe(host.counts().last_identity).c_str());
            rc = kExitOk;
        } else {
            std::fprintf(stderr, "insole link: %s: no identity record within %g s\n", so.device.c_str(), timeout);
        }
        host.stop_stream(500);
    } else {
        sl::IdentityRecord reply;
        if (!host.set_identity(rec, static_cast<int>(timeout * 1000), reply, &g_stop)) {
            std::fprintf(stderr, "insole link: %s: the board did not answer the identity command within %g s\n",
                         so.device.c_str(), timeout);
        } else if (reply.status != sl::IdentityStatus::Ok) {
            std::fprintf(stderr, "insole link: %s: the board refused field '%s': %s; in force: %s\n", so.device.c_str(),
                         sl::identity_status_field(reply.status), sl::identity_status_text(reply.status),
                         describe(reply).c_str());
        } else {
            std::fprintf(stdout, "%s\n", describe(reply).c_str());
            rc = kExitOk;
        }
    }
    std::signal(SIGINT, SIG_DFL);
    return rc;
}

}  // namespace insole::cli
