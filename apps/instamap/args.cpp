#include "args.hpp"

#include <algorithm>
#include <iostream>
#include <sstream>
#include <thread>

#include <omp.h>

#include "instamap/io/tum_list.hpp"

namespace instamap::cli {

double parseNumber(const std::string& option, const std::string& text) {
  double v = 0.0;
  if (!io::parseFiniteDouble(text, v)) throw UsageError(option + ": '" + text + "' is not a finite number");
  return v;
}

int maxThreads() {
  const unsigned cores = std::thread::hardware_concurrency();
  return std::max(64, 4 * static_cast<int>(cores));
}

void applyThreads(int threads) {
  if (threads < 0) throw UsageError("--threads: must be 0 (all cores) or a positive count, got " + std::to_string(threads));
  if (threads > maxThreads()) {
    throw UsageError("--threads: " + std::to_string(threads) + " is more than the " + std::to_string(maxThreads()) +
                     " accepted on this machine (" + std::to_string(std::thread::hardware_concurrency()) +
                     " cores; 0 = all cores)");
  }
  if (threads > 0) omp_set_num_threads(threads);
}

int parseInt(const std::string& option, const std::string& text) {
  const double v = parseNumber(option, text);
  if (v != static_cast<double>(static_cast<long long>(v)) || v < -2147483648.0 || v > 2147483647.0) {
    throw UsageError(option + ": '" + text + "' is not an integer");
  }
  return static_cast<int>(v);
}

Args::Args(std::string command, std::string summary) : command_(std::move(command)), summary_(std::move(summary)) {}

Args& Args::positional(const std::string& name, const std::string& help, std::string* target, bool required) {
  pos_.push_back({name, help, target, required});
  return *this;
}

Args& Args::positionals(const std::string& name, const std::string& help, std::vector<std::string>* target) {
  rest_name_ = name;
  rest_help_ = help;
  rest_ = target;
  return *this;
}

Args& Args::option(const std::string& name, const std::string& metavar, const std::string& help, std::string* target) {
  opts_.push_back({name, metavar, help, *target, false, [target](const std::string& v) { *target = v; }});
  return *this;
}

Args& Args::option(const std::string& name, const std::string& metavar, const std::string& help, double* target) {
  std::ostringstream d;
  d << *target;
  opts_.push_back({name, metavar, help, d.str(), false, [name, target](const std::string& v) { *target = parseNumber(name, v); }});
  return *this;
}

Args& Args::option(const std::string& name, const std::string& metavar, const std::string& help, int* target) {
  opts_.push_back({name, metavar, help, std::to_string(*target), false,
                   [name, target](const std::string& v) { *target = parseInt(name, v); }});
  return *this;
}

Args& Args::option(const std::string& name, const std::string& help, bool* target) {
  opts_.push_back({name, "", help, "", true, [target](const std::string&) { *target = true; }});
  return *this;
}

bool Args::given(const std::string& name) const {
  return std::find(given_.begin(), given_.end(), name) != given_.end();
}

bool Args::parse(const std::vector<std::string>& args) {
  std::size_t next_pos = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << help();
      return false;
    }
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      std::string name = a, value;
      bool has_value = false;
      if (const auto eq = a.find('='); eq != std::string::npos) {
        name = a.substr(0, eq);
        value = a.substr(eq + 1);
        has_value = true;
      }
      const auto it = std::find_if(opts_.begin(), opts_.end(), [&](const Opt& o) { return o.name == name; });
      if (it == opts_.end()) throw UsageError("unknown option " + name + " (see --help)");
      if (!it->is_flag && !has_value) {
        if (i + 1 >= args.size()) throw UsageError(name + " needs a value (" + it->metavar + ")");
        value = args[++i];
      } else if (it->is_flag && has_value) {
        throw UsageError(name + " takes no value");
      }
      it->set(value);
      given_.push_back(name);
      continue;
    }
    if (next_pos >= pos_.size()) {
      if (!rest_) throw UsageError("unexpected argument '" + a + "' (see --help)");
      rest_->push_back(a);
      continue;
    }
    *pos_[next_pos++].target = a;
  }
  for (std::size_t k = next_pos; k < pos_.size(); ++k) {
    if (pos_[k].required) throw UsageError("missing argument " + pos_[k].name + " (see --help)");
  }
  return true;
}

std::string Args::help() const {
  std::ostringstream s;
  s << "usage: instamap " << command_;
  for (const auto& p : pos_) s << ' ' << (p.required ? p.name : "[" + p.name + "]");
  if (rest_) s << ' ' << rest_name_ << "...";
  if (!opts_.empty()) s << " [options]";
  s << "\n\n" << summary_ << "\n";
  if (!pos_.empty() || rest_) {
    s << "\narguments:\n";
    for (const auto& p : pos_) s << "  " << p.name << std::string(p.name.size() < 22 ? 22 - p.name.size() : 1, ' ') << p.help << '\n';
    if (rest_) s << "  " << rest_name_ << "..." << std::string(rest_name_.size() < 19 ? 19 - rest_name_.size() : 1, ' ') << rest_help_ << '\n';
  }
  s << "\noptions:\n";
  for (const auto& o : opts_) {
    std::string lhs = o.name + (o.is_flag ? "" : " " + o.metavar);
    s << "  " << lhs << std::string(lhs.size() < 22 ? 22 - lhs.size() : 1, ' ') << o.help;
    if (!o.is_flag && !o.default_text.empty()) s << " [default: " << o.default_text << "]";
    s << '\n';
  }
  s << "  --help                show this help\n";
  return s.str();
}

}  // namespace instamap::cli
