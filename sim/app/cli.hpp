// Small command-line toolkit shared by the `insole` subcommands: declared options, parsed
// values with typed accessors, and the errors that map to exit codes.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace insole::cli {

// Exit codes of every subcommand.
enum ExitCode : int {
    kExitOk = 0,
    kExitFailure = 1,   // I/O error, unreadable input, navigator failure
    kExitUsage = 2,     // bad arguments
    kExitDamaged = 3,   // input truncated/corrupted: the valid prefix was processed
};

// Bad arguments: reported with a pointer to --help, exit kExitUsage.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// One grammar for every command: -o/--output names the primary output, --truth a truth file,
// --help prints the usage. An old spelling stays accepted for one release as `deprecated`: it
// sets the option and prints "insole CMD: warning: OLD is deprecated, use NEW" on stderr.
struct OptionSpec {
    std::string name;        // "--output"
    bool takes_value = false;
    std::string alias{};     // "-o", optional
    std::string deprecated{};  // "--csv": old spelling, warns; optional
    bool repeatable = false;   // may be given more than once: values() has them in order
};

class ParsedArgs {
public:
    bool help = false;                   // --help / -h was given
    std::vector<std::string> positional;

    bool flag(const std::string& name) const { return flags_.count(name) != 0; }
    std::optional<std::string> value(const std::string& name) const;  // the first, if repeated
    std::vector<std::string> values(const std::string& name) const;    // every one, in order
    std::string required(const std::string& name) const;  // UsageError when absent
    double number(const std::string& name, double fallback) const;
    std::uint64_t count(const std::string& name, std::uint64_t fallback) const;

private:
    friend ParsedArgs parse_args(const std::vector<std::string>&, const std::vector<OptionSpec>&);
    std::map<std::string, std::vector<std::string>> values_;
    std::set<std::string> flags_;
};

// The program name of the warnings ("insole replay"); main() sets it before running a command.
void set_program_name(const std::string& name);

// The one deprecation line on stderr: "<program>: warning: <old> is deprecated, use <now>".
void warn_deprecated(const std::string& old_spelling, const std::string& now);

// "--name value", "--name=value", "-o value", flags and positionals, in any order. Unknown options,
// a missing value or a repeated option (unless repeatable) throw UsageError.
ParsedArgs parse_args(const std::vector<std::string>& argv, const std::vector<OptionSpec>& spec);

// Exactly `n` positional arguments named in `what` (for the message), else UsageError.
void expect_positionals(const ParsedArgs& args, std::size_t n, const char* what);

// The heading aid's --method names, as MagConfig::method codes: zupt 0, qsf 1, iqsf 2, proposed 3
// (UsageError naming the known ones otherwise); and back ("?" for a code out of range).
std::uint32_t heading_method(const std::string& name);
const char* heading_method_name(std::uint32_t code);

}  // namespace insole::cli
