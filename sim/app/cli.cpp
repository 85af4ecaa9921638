#include "cli.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace insole::cli {
namespace {

std::string& program_name() {
    static std::string name = "insole";
    return name;
}

const OptionSpec* find(const std::vector<OptionSpec>& spec, const std::string& name, bool* deprecated) {
    *deprecated = false;
    for (const auto& o : spec) {
        if (o.name == name || (!o.alias.empty() && o.alias == name)) return &o;
        if (!o.deprecated.empty() && o.deprecated == name) {
            *deprecated = true;
            return &o;
        }
    }
    return nullptr;
}

}  // namespace

void set_program_name(const std::string& name) { program_name() = name; }

void warn_deprecated(const std::string& old_spelling, const std::string& now) {
    std::fprintf(stderr, "%s: warning: %s is deprecated, use %s\n", program_name().c_str(), old_spelling.c_str(),
                 now.c_str());
}

std::optional<std::string> ParsedArgs::value(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    return it->second.front();
}

std::vector<std::string> ParsedArgs::values(const std::string& name) const {
    const auto it = values_.find(name);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::string ParsedArgs::required(const std::string& name) const {
    auto v = value(name);
    if (!v) throw UsageError("missing required option " + name);
    return *v;
}

double ParsedArgs::number(const std::string& name, double fallback) const {
    const auto v = value(name);
    if (!v) return fallback;
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(v->c_str(), &end);
    if (v->empty() || *end != '\0' || errno == ERANGE || !std::isfinite(x))
        throw UsageError(name + ": '" + *v + "' is not a number");
    return x;
}

std::uint64_t ParsedArgs::count(const std::string& name, std::uint64_t fallback) const {
    const auto v = value(name);
    if (!v) return fallback;
    char* end = nullptr;
    errno = 0;
    const unsigned long long x = std::strtoull(v->c_str(), &end, 10);
    if (v->empty() || (*v)[0] == '-' || *end != '\0' || errno == ERANGE)
        throw UsageError(name + ": '" + *v + "' is not a non-negative integer");
    return x;
}

ParsedArgs parse_args(const std::vector<std::string>& argv, const std::vector<OptionSpec>& spec) {
    ParsedArgs out;
    for (std::size_t i = 0; i < argv.size(); ++i) {
        std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            out.help = true;
            continue;
        }
        if (arg.size() < 2 || arg[0] != '-') {
            out.positional.push_back(arg);
            continue;
        }
        std::optional<std::string> inline_value;
        if (const auto eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string::npos) {
            inline_value = arg.substr(eq + 1);
            arg.resize(eq);
        }
        bool deprecated = false;
        const OptionSpec* o = find(spec, arg, &deprecated);
        if (o == nullptr) throw UsageError("unknown option " + arg);
        if (deprecated) warn_deprecated(arg, o->alias.empty() ? o->name : o->alias);
        if ((out.values_.count(o->name) && !o->repeatable) || out.flags_.count(o->name))
            throw UsageError("option " + o->name + " given twice");
        if (!o->takes_value) {
            if (inline_value) throw UsageError("option " + o->name + " takes no value");
            out.flags_.insert(o->name);
            continue;
        }
        if (inline_value) {
            out.values_[o->name].push_back(*inline_value);
        } else {
            if (i + 1 >= argv.size()) throw UsageError("option " + o->name + " needs a value");
            out.values_[o->name].push_back(argv[++i]);
        }
    }
    return out;
}

namespace {
constexpr const char* kHeadingMethods[] = {"zupt", "qsf", "iqsf", "proposed"};
}

std::uint32_t heading_method(const std::string& name) {
    for (std::uint32_t i = 0; i < 4; ++i)
        if (name == kHeadingMethods[i]) return i;
    throw UsageError("unknown method '" + name + "' (zupt, qsf, iqsf, proposed)");
}

const char* heading_method_name(std::uint32_t code) { return code < 4 ? kHeadingMethods[code] : "?"; }

void expect_positionals(const ParsedArgs& args, std::size_t n, const char* what) {
    if (args.positional.size() < n) throw UsageError(std::string("missing ") + what);
    if (args.positional.size() > n) throw UsageError("unexpected argument '" + args.positional[n] + "'");
}

}  // namespace insole::cli
