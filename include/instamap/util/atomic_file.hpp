#pragma once
/// Output files that are complete or absent: every byte goes to a temporary
/// sibling (".<name>.tmp-<pid>-<n>"), which is flushed, checked, fsync'ed,
/// closed and only then renamed over the target. A failure at any step (a full
/// disk, a quota, a size limit, a removed folder) throws InputError naming the
/// target file and the system's reason, and the temporary is removed; the
/// previous content of the target, if any, stays untouched.
#include <cstddef>
#include <filesystem>
#include <ostream>
#include <streambuf>
#include <string>
#include <string_view>
#include <vector>

namespace instamap::util {

class AtomicFile {
public:
  /// Creates the temporary file next to `target` (throws InputError).
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();  ///< removes the temporary unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Buffered stream onto the temporary; errors surface at commit().
  std::ostream& stream() { return stream_; }
  void write(const void* data, std::size_t bytes);
  /// Flush, fsync, close, rename; throws InputError naming the target.
  void commit();
  const std::filesystem::path& target() const { return target_; }

private:
  class Buffer : public std::streambuf {
  public:
    explicit Buffer(AtomicFile& owner);
  protected:
    int_type overflow(int_type ch) override;
    std::streamsize xsputn(const char* s, std::streamsize n) override;
    int sync() override;
  private:
    AtomicFile& owner_;
    std::vector<char> buf_;
  };
  void writeRaw(const char* data, std::size_t bytes);  // records the first error
  [[noreturn]] void fail(const std::string& what);

  std::filesystem::path target_, temp_;
  int fd_ = -1;
  int error_ = 0;  // errno of the first failed write
  bool committed_ = false;
  Buffer buffer_;
  std::ostream stream_;
};

/// Whole-file helpers on top of AtomicFile.
void writeFileAtomically(const std::filesystem::path& file, std::string_view bytes);

}  // namespace instamap::util
