#include "instamap/util/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

#include "instamap/core/error.hpp"

namespace fs = std::filesystem;

namespace instamap::util {
namespace {

std::atomic<unsigned long> g_counter{0};  // distinct temporaries within one process

std::string reason(int err) { return std::strerror(err); }

}  // namespace

AtomicFile::Buffer::Buffer(AtomicFile& owner) : owner_(owner), buf_(1 << 16) {
  setp(buf_.data(), buf_.data() + buf_.size());
}

AtomicFile::Buffer::int_type AtomicFile::Buffer::overflow(int_type ch) {
  sync();
  if (ch != traits_type::eof()) {
    *pptr() = traits_type::to_char_type(ch);
    pbump(1);
  }
  return traits_type::not_eof(ch);
}

std::streamsize AtomicFile::Buffer::xsputn(const char* s, std::streamsize n) {
  if (n >= static_cast<std::streamsize>(buf_.size())) {
    sync();
    owner_.writeRaw(s, static_cast<std::size_t>(n));
    return n;
  }
  for (std::streamsize done = 0; done < n;) {
    const std::streamsize room = epptr() - pptr();
    const std::streamsize k = std::min(room, n - done);
    std::memcpy(pptr(), s + done, static_cast<std::size_t>(k));
    pbump(static_cast<int>(k));
    done += k;
    if (pptr() == epptr()) sync();
  }
  return n;
}

int AtomicFile::Buffer::sync() {
  const auto n = static_cast<std::size_t>(pptr() - pbase());
  if (n) owner_.writeRaw(pbase(), n);
  setp(buf_.data(), buf_.data() + buf_.size());
  return 0;
}

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)), buffer_(*this), stream_(&buffer_) {
  const fs::path dir = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  if (target_.filename().empty()) throw InputError(target_, "not a file name");
  std::error_code ec;
  if (fs::is_directory(target_, ec)) throw InputError(target_, "is a folder; cannot write a file there");
  if (!fs::is_directory(dir, ec)) throw InputError(target_, "cannot write: folder " + dir.string() + " does not exist");
  temp_ = dir / ("." + target_.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                 std::to_string(g_counter.fetch_add(1)));
  fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ < 0) throw InputError(target_, "cannot open for writing: " + reason(errno));
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) ::unlink(temp_.c_str());
}

void AtomicFile::writeRaw(const char* data, std::size_t bytes) {
  while (bytes > 0 && error_ == 0) {
    const ssize_t w = ::write(fd_, data, bytes);
    if (w < 0) {
      if (errno == EINTR) continue;
      error_ = errno;
      return;
    }
    data += w;
    bytes -= static_cast<std::size_t>(w);
  }
}

void AtomicFile::write(const void* data, std::size_t bytes) {
  stream_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}

void AtomicFile::fail(const std::string& what) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(temp_.c_str());
  throw InputError(target_, what);
}

void AtomicFile::commit() {
  if (committed_) return;
  stream_.flush();
  if (error_ != 0) fail("write failed: " + reason(error_));
  if (!stream_) fail("write failed");
  if (::fsync(fd_) != 0) fail("write failed (fsync): " + reason(errno));
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(temp_.c_str());
    throw InputError(target_, "write failed (close): " + reason(e));
  }
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    const int e = errno;
    ::unlink(temp_.c_str());
    throw InputError(target_, "cannot write: " + reason(e));
  }
  committed_ = true;
}

void writeFileAtomically(const fs::path& file, std::string_view bytes) {
  AtomicFile f(file);
  f.write(bytes.data(), bytes.size());
  f.commit();
}

}  // namespace instamap::util
