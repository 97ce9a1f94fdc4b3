#include "instamap/io/sequence.hpp"

#include <algorithm>
#include <chrono>
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/io/tum_list.hpp"

namespace fs = std::filesystem;

namespace instamap::io {
namespace {

bool startsWithDir(const std::string& path, const char* dir) {
  const fs::path p(path);
  return !p.empty() && p.begin()->string().find(dir) != std::string::npos;
}

/// associations.txt is "t_rgb rgb_file t_depth depth_file". File names with
/// spaces split into more columns: the second timestamp is then the one column
/// between two file names that is a number; anything else is ambiguous.
void splitAssociation(const fs::path& file, ListEntry& e) {
  if (e.fields.size() == 3) return;
  std::vector<std::size_t> stamps;
  for (std::size_t k = 1; k + 1 < e.fields.size(); ++k) {
    double t = 0.0;
    if (parseFiniteDouble(e.fields[k], t)) stamps.push_back(k);
  }
  if (stamps.size() != 1) {
    throw InputError(file, e.line, "expected 4 columns 'timestamp rgb_file timestamp depth_file', found " +
                                       std::to_string(e.fields.size() + 1) +
                                       (stamps.empty() ? "" : " (file names with spaces are ambiguous here)"));
  }
  auto join = [&](std::size_t a, std::size_t b) {
    std::string s;
    for (std::size_t k = a; k < b; ++k) s += (k > a ? " " : "") + e.fields[k];
    return s;
  };
  const std::size_t k = stamps[0];
  e.fields = {join(0, k), e.fields[k], join(k + 1, e.fields.size())};
}

void checkSorted(const fs::path& file, const std::vector<ListEntry>& entries) {
  for (std::size_t i = 1; i < entries.size(); ++i) {
    if (entries[i].timestamp <= entries[i - 1].timestamp) {
      throw InputError(file, entries[i].line,
                       "timestamps are not strictly increasing (" + entries[i].stamp_text +
                           " after " + entries[i - 1].stamp_text + ")");
    }
  }
}

FrameInfo makeInfo(const fs::path& dir, const ListEntry& rgb, const std::string& rgb_path,
                   double t_depth, const std::string& depth_path) {
  FrameInfo f;
  f.timestamp = rgb.timestamp;
  f.stamp_text = rgb.stamp_text;
  f.depth_timestamp = t_depth;
  f.rgb = dir / rgb_path;
  f.depth = dir / depth_path;
  f.stem = fs::path(rgb_path).stem().string();
  return f;
}

}  // namespace

Sequence Sequence::open(const fs::path& dir_in, const SequenceOptions& options) {
  if (!fs::is_directory(dir_in)) {
    throw InputError(dir_in, fs::exists(dir_in) ? "not a folder" : "sequence folder not found");
  }
  Sequence seq;
  seq.dir_ = fs::absolute(dir_in).lexically_normal();
  const fs::path assoc = seq.dir_ / "associations.txt";
  if (fs::exists(assoc)) {
    auto entries = readList(assoc, 3);
    for (auto& e : entries) {
      splitAssociation(assoc, e);
      double t2 = 0.0;
      if (!parseFiniteDouble(e.fields[1], t2)) {
        throw InputError(assoc, e.line, "timestamp '" + e.fields[1] + "' is not a finite number");
      }
      // Either column order: "t_rgb rgb/.. t_depth depth/.." or the reverse.
      const bool depth_first = startsWithDir(e.fields[0], "depth") && !startsWithDir(e.fields[2], "depth");
      if (depth_first) {
        ListEntry rgb{t2, e.fields[1], {}, {}, e.line};
        seq.frames_.push_back(makeInfo(seq.dir_, rgb, e.fields[2], e.timestamp, e.fields[0]));
      } else {
        seq.frames_.push_back(makeInfo(seq.dir_, e, e.fields[0], t2, e.fields[2]));
      }
    }
    for (std::size_t i = 1; i < seq.frames_.size(); ++i) {
      if (seq.frames_[i].timestamp <= seq.frames_[i - 1].timestamp) {
        throw InputError(assoc, entries[i].line, "rgb timestamps are not strictly increasing");
      }
    }
    seq.list_source_ = "associations.txt";
  } else {
    const fs::path rgb_txt = seq.dir_ / "rgb.txt", depth_txt = seq.dir_ / "depth.txt";
    if (!fs::exists(rgb_txt)) {
      throw InputError(seq.dir_, "neither associations.txt nor rgb.txt found (not a TUM RGB-D folder)");
    }
    if (!fs::exists(depth_txt)) throw InputError(depth_txt, "file not found");
    const auto rgb = readList(rgb_txt, 1);
    const auto depth = readList(depth_txt, 1);
    checkSorted(rgb_txt, rgb);
    checkSorted(depth_txt, depth);
    std::vector<double> ta, tb;
    for (const auto& e : rgb) ta.push_back(e.timestamp);
    for (const auto& e : depth) tb.push_back(e.timestamp);
    // "timestamp filename": the file name is the rest of the line (it may hold spaces).
    for (const auto& [i, j] : associate(ta, tb, options.max_dt)) {
      seq.frames_.push_back(makeInfo(seq.dir_, rgb[i], rgb[i].rest, depth[j].timestamp, depth[j].rest));
    }
    seq.list_source_ = "rgb.txt+depth.txt";
    if (seq.frames_.empty() && !rgb.empty() && !depth.empty()) {
      throw InputError(rgb_txt, "no rgb frame has a depth frame within " +
                                    std::to_string(options.max_dt) + " s");
    }
  }
  if (seq.frames_.empty()) throw InputError(seq.dir_, "the sequence has no frames");
  seq.camera_ = resolveCamera(seq.dir_, options.camera);
  return seq;
}

Frame Sequence::load(std::size_t i) const {
  Frame f;
  f.index = i;
  f.info = frames_.at(i);
  f.rgb = readImage(f.info.rgb, cv::IMREAD_UNCHANGED, "image file");
  if (f.rgb.depth() != CV_8U) {
    throw InputError(f.info.rgb, "colour image must be 8-bit, found " + std::to_string(8 * f.rgb.elemSize1()) + "-bit");
  }
  if (f.rgb.channels() == 1) {
    cv::cvtColor(f.rgb, f.rgb, cv::COLOR_GRAY2BGR);
  } else if (f.rgb.channels() == 4) {
    cv::cvtColor(f.rgb, f.rgb, cv::COLOR_BGRA2BGR);
  } else if (f.rgb.channels() != 3) {
    throw InputError(f.info.rgb, "colour image has " + std::to_string(f.rgb.channels()) + " channels");
  }
  f.depth = readImage(f.info.depth, cv::IMREAD_UNCHANGED, "image file");
  if (f.depth.type() != CV_16UC1) {
    const std::string what = f.depth.depth() == CV_8U ? "8-bit" : "not 16-bit single-channel";
    throw InputError(f.info.depth, "depth image is " + what + "; expected a 16-bit single-channel PNG");
  }
  if (f.depth.size() != f.rgb.size()) {
    throw InputError(f.info.depth, "depth is " + std::to_string(f.depth.cols) + "x" +
                                       std::to_string(f.depth.rows) + " but colour " +
                                       f.info.rgb.filename().string() + " is " +
                                       std::to_string(f.rgb.cols) + "x" + std::to_string(f.rgb.rows));
  }
  std::lock_guard<std::mutex> lock(size_->mutex);
  if (size_->width == 0) {
    if (const std::string s = imageSizeProblem(f.rgb.cols, f.rgb.rows); !s.empty()) throw InputError(f.info.rgb, s);
    const std::string p = camera_.K.problem(f.rgb.cols, f.rgb.rows);
    if (!p.empty()) throw InputError(f.info.rgb, "bad intrinsics (" + camera_.source + "): " + p);
    size_->width = f.rgb.cols;
    size_->height = f.rgb.rows;
  } else if (f.rgb.cols != size_->width || f.rgb.rows != size_->height) {
    throw InputError(f.info.rgb, "image is " + std::to_string(f.rgb.cols) + "x" +
                                     std::to_string(f.rgb.rows) + " but the sequence is " +
                                     std::to_string(size_->width) + "x" + std::to_string(size_->height));
  }
  return f;
}

FrameStream::FrameStream(const Sequence& sequence, std::size_t first, std::size_t count,
                         std::size_t read_ahead)
    : sequence_(sequence),
      next_index_(std::min(first, sequence.size())),
      end_(std::min(sequence.size(), first + count)),
      read_ahead_(std::max<std::size_t>(1, read_ahead)) {
  worker_ = std::thread([this] { run(); });
}

FrameStream::~FrameStream() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  worker_.join();
}

void FrameStream::run() {
  for (std::size_t i = next_index_; i < end_; ++i) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || queue_.size() < read_ahead_; });
      if (stop_) return;
    }
    try {
      Frame f = sequence_.load(i);
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(f));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      done_ = true;
      cv_.notify_all();
      return;
    }
    cv_.notify_all();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = true;
  cv_.notify_all();
}

std::optional<Frame> FrameStream::next() {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return !queue_.empty() || done_; });
  last_wait_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!queue_.empty()) {
    Frame f = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    cv_.notify_all();
    return f;
  }
  if (error_) std::rethrow_exception(error_);
  return std::nullopt;
}

}  // namespace instamap::io
