#pragma once
/// Reading RGB-D sequences in the TUM RGB-D layout, streamed frame by frame.
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/io/camera_config.hpp"

namespace instamap::io {

struct FrameInfo {
  double timestamp = 0.0;        ///< rgb timestamp (the frame's time)
  std::string stamp_text;        ///< rgb timestamp as written in the list
  double depth_timestamp = 0.0;
  std::filesystem::path rgb;     ///< absolute paths
  std::filesystem::path depth;
  std::string stem;              ///< rgb file name without extension
};

struct Frame {
  std::size_t index = 0;
  FrameInfo info;
  cv::Mat rgb;    ///< CV_8UC3, BGR (OpenCV order)
  cv::Mat depth;  ///< CV_16UC1, raw sensor units (see CameraModel)
};

struct SequenceOptions {
  CameraOverrides camera;
  double max_dt = 0.02;  ///< rgb/depth association window when associations.txt is absent
};

/// A sequence folder: its frame list and camera. Images are read on demand.
class Sequence {
public:
  /// Reads the lists and the camera. Throws InputError for a missing folder or
  /// list, malformed or unsorted entries, an empty sequence, bad intrinsics.
  static Sequence open(const std::filesystem::path& dir, const SequenceOptions& options = {});

  const std::filesystem::path& dir() const { return dir_; }
  const CameraModel& camera() const { return camera_; }
  std::size_t size() const { return frames_.size(); }
  const FrameInfo& info(std::size_t i) const { return frames_.at(i); }
  /// How the frame list was built ("associations.txt" or "rgb.txt+depth.txt").
  const std::string& listSource() const { return list_source_; }

  /// Loads and checks one frame: both files exist and decode, colour is 8-bit,
  /// depth is 16-bit single channel, sizes agree with each other and with the
  /// first frame, and the intrinsics suit the size. Throws InputError.
  Frame load(std::size_t i) const;

private:
  std::filesystem::path dir_;
  CameraModel camera_;
  std::vector<FrameInfo> frames_;
  std::string list_source_;
  struct ImageSize {  // fixed by the first loaded frame; shared by copies
    std::mutex mutex;
    int width = 0, height = 0;
  };
  std::shared_ptr<ImageSize> size_ = std::make_shared<ImageSize>();

  Sequence() = default;
};

/// Streams frames [first, first+count) in order with a reader thread keeping up
/// to `read_ahead` decoded frames ready. A load error is rethrown by next().
class FrameStream {
public:
  FrameStream(const Sequence& sequence, std::size_t first, std::size_t count,
              std::size_t read_ahead = 4);
  ~FrameStream();
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  /// The next frame, or nullopt at the end. Throws what the reader hit.
  std::optional<Frame> next();
  /// How long the last next() waited for the reader (ms): the frame's decode
  /// time that did not overlap the mapper's work.
  double lastWaitMs() const { return last_wait_ms_; }

private:
  void run();

  const Sequence& sequence_;
  std::size_t next_index_, end_, read_ahead_;
  double last_wait_ms_ = 0.0;
  std::deque<Frame> queue_;
  std::exception_ptr error_;
  bool done_ = false, stop_ = false;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::thread worker_;
};

}  // namespace instamap::io
