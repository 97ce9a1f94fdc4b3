#pragma once
// Command-line parsing for instamap's subcommands: declared options produce
// the --help text, so usage and parsing cannot drift apart.
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace instamap::cli {

/// Wrong usage; main prints "instamap <cmd>: <message>" and exits 2.
class UsageError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

class Args {
public:
  Args(std::string command, std::string summary);

  /// Positional argument (in declaration order).
  Args& positional(const std::string& name, const std::string& help, std::string* target, bool required = true);
  /// All remaining positional arguments (one or more), after the others.
  Args& positionals(const std::string& name, const std::string& help, std::vector<std::string>* target);
  /// --name VALUE options; the current value of *target is shown as the default.
  Args& option(const std::string& name, const std::string& metavar, const std::string& help, std::string* target);
  Args& option(const std::string& name, const std::string& metavar, const std::string& help, double* target);
  Args& option(const std::string& name, const std::string& metavar, const std::string& help, int* target);
  Args& option(const std::string& name, const std::string& help, bool* target);  ///< flag

  /// Parses; returns false when --help was given (and printed). Throws UsageError.
  bool parse(const std::vector<std::string>& args);
  /// True when the option appeared on the command line.
  bool given(const std::string& name) const;
  std::string help() const;

private:
  struct Opt {
    std::string name, metavar, help, default_text;
    bool is_flag = false;
    std::function<void(const std::string&)> set;
  };
  struct Pos {
    std::string name, help;
    std::string* target;
    bool required;
  };
  std::string command_, summary_;
  std::vector<Opt> opts_;
  std::vector<Pos> pos_;
  std::string rest_name_, rest_help_;
  std::vector<std::string>* rest_ = nullptr;
  std::vector<std::string> given_;
};

double parseNumber(const std::string& option, const std::string& text);
/// The largest --threads value accepted: more threads than this only slow
/// the per-pixel loops down (and libgomp crashes on absurd counts).
int maxThreads();
/// Checks --threads (0 = all cores, 1..maxThreads()) and sets OpenMP's count.
void applyThreads(int threads);
int parseInt(const std::string& option, const std::string& text);

}  // namespace instamap::cli
