#pragma once
/// TUM RGB-D list files ("t path" per line, '#' comments) and the timestamp
/// association of the benchmark's associate.py.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace instamap::io {

struct ListEntry {
  double timestamp = 0.0;
  std::string stamp_text;  ///< the timestamp exactly as written, kept for output
  std::vector<std::string> fields;  ///< the remaining columns
  std::string rest;        ///< the text after the timestamp, as written (trimmed): a file name with spaces
  std::size_t line = 0;    ///< 1-based line number, for messages
};

/// Reads a TUM list. Commas and tabs count as spaces, '#' lines are comments,
/// a UTF-8 byte-order mark at the start is ignored.
/// Throws InputError naming file and line for a non-numeric or non-finite
/// timestamp, or when an entry has fewer than min_fields columns after the stamp.
std::vector<ListEntry> readList(const std::filesystem::path& file, std::size_t min_fields = 1);

/// Index pairs (into a, into b) as associate.py makes them: all pairs with
/// |ta - tb| < max_dt (strict), taken greedily by smallest difference (ties by
/// smaller ta, then tb), each entry used once; result sorted by a's index.
std::vector<std::pair<std::size_t, std::size_t>> associate(const std::vector<double>& a,
                                                           const std::vector<double>& b,
                                                           double max_dt = 0.02,
                                                           double offset = 0.0);

/// Parses a double, accepting only a full, finite number.
bool parseFiniteDouble(const std::string& text, double& value);

}  // namespace instamap::io
