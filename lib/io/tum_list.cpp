#include "instamap/io/tum_list.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <tuple>

#include "instamap/core/error.hpp"
#include "instamap/util/input_file.hpp"

namespace instamap::io {

bool parseFiniteDouble(const std::string& text, double& value) {
  if (text.empty()) return false;
  const char* begin = text.data();
  if (*begin == '+') ++begin;  // from_chars rejects a leading '+'
  const auto r = std::from_chars(begin, text.data() + text.size(), value);
  return r.ec == std::errc() && r.ptr == text.data() + text.size() && std::isfinite(value);
}

std::vector<ListEntry> readList(const std::filesystem::path& file, std::size_t min_fields) {
  std::ifstream in = util::openInputFile(file);
  std::vector<ListEntry> entries;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) util::stripUtf8Bom(line);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string raw = line;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::replace(line.begin(), line.end(), '\t', ' ');
    std::istringstream ss(line);
    std::string first;
    if (!(ss >> first) || first[0] == '#') continue;
    ListEntry e;
    e.line = line_no;
    e.stamp_text = first;
    if (!parseFiniteDouble(first, e.timestamp)) {
      throw InputError(file, line_no, "timestamp '" + first + "' is not a finite number");
    }
    for (std::string f; ss >> f;) e.fields.push_back(f);
    if (const std::size_t at = raw.find(first); at != std::string::npos) {
      const std::size_t b = raw.find_first_not_of(" \t", at + first.size());
      const std::size_t end = raw.find_last_not_of(" \t");
      if (b != std::string::npos && end != std::string::npos && end >= b) e.rest = raw.substr(b, end - b + 1);
    }
    if (e.fields.size() < min_fields) {
      throw InputError(file, line_no,
                       "expected " + std::to_string(min_fields + 1) + " columns, found " +
                           std::to_string(e.fields.size() + 1));
    }
    entries.push_back(std::move(e));
  }
  if (in.bad()) throw InputError(file, "read error");
  return entries;
}

std::vector<std::pair<std::size_t, std::size_t>> associate(const std::vector<double>& a,
                                                           const std::vector<double>& b,
                                                           double max_dt, double offset) {
  // Candidate pairs; b is searched through a sorted index so that long lists
  // stay O(n log n) instead of associate.py's O(n m).
  std::vector<std::size_t> order_b(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) order_b[j] = j;
  std::sort(order_b.begin(), order_b.end(), [&](std::size_t x, std::size_t y) { return b[x] < b[y]; });
  std::vector<double> sorted_b(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) sorted_b[j] = b[order_b[j]] + offset;

  std::vector<std::tuple<double, double, double, std::size_t, std::size_t>> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto lo = std::lower_bound(sorted_b.begin(), sorted_b.end(), a[i] - max_dt);
    for (auto it = lo; it != sorted_b.end() && *it <= a[i] + max_dt; ++it) {
      const std::size_t j = order_b[static_cast<std::size_t>(it - sorted_b.begin())];
      const double diff = std::abs(a[i] - (b[j] + offset));
      if (diff < max_dt) candidates.emplace_back(diff, a[i], b[j], i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<char> used_a(a.size(), 0), used_b(b.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> matches;
  for (const auto& [diff, ta, tb, i, j] : candidates) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = 1;
    matches.emplace_back(i, j);
  }
  std::sort(matches.begin(), matches.end(),
            [&](const auto& x, const auto& y) { return a[x.first] < a[y.first]; });
  return matches;
}

}  // namespace instamap::io
