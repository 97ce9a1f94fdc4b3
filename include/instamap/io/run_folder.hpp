#pragma once
/// Output folders that never destroy or mix up a user's data.
///
/// A command that writes a folder of results (`instamap run --out`, `demo
/// --work`, `synth OUT`) first prepares it with OutputFolder::prepare:
///  - the folder must not be, lie inside, or contain any of the command's
///    inputs (the sequence, a predictions folder, a config or model file);
///  - a missing folder is created, an empty one is used;
///  - a folder holding an earlier instamap output of the same kind (it has a
///    marker file ".instamap.json") is refused unless `replace` is set; then
///    exactly the files and folders that the marker says that output owned are
///    removed first, and nothing else;
///  - any other non-empty folder is refused.
/// The marker is written before any result, with state "running", and set to
/// "complete" (or "interrupted") by finish(): a folder whose marker still says
/// "running" holds the remains of a run that was killed, and readers of results
/// (eval iou) refuse it.
#include <filesystem>
#include <string>
#include <vector>

namespace instamap::io {

/// What an output of one kind owns inside its folder.
struct OutputLayout {
  std::string kind;                 ///< "run", "demo", "sequence"
  std::vector<std::string> files;   ///< files at the top level
  /// Sub-folders with the extension of the files owned in them ("masks", ".png").
  std::vector<std::pair<std::string, std::string>> folders;
  std::vector<std::string> trees;   ///< sub-folders owned with everything in them
  /// The option that lets the command replace an earlier output ("" = never).
  std::string replace_option = "--overwrite";
};

/// The layouts of instamap's commands.
OutputLayout runLayout();
OutputLayout demoLayout();
OutputLayout sequenceLayout();

class OutputFolder {
public:
  /// Throws InputError naming the folder and the reason it is refused.
  static OutputFolder prepare(const std::filesystem::path& dir, const OutputLayout& layout,
                              const std::vector<std::filesystem::path>& inputs, bool replace);
  const std::filesystem::path& dir() const { return dir_; }
  /// Marks the output complete, or interrupted (results so far).
  void finish(bool interrupted = false);

private:
  OutputFolder(std::filesystem::path dir, OutputLayout layout) : dir_(std::move(dir)), layout_(std::move(layout)) {}
  void writeMarker(const std::string& state) const;
  std::filesystem::path dir_;
  OutputLayout layout_;
};

/// The marker's file name inside an output folder.
inline constexpr const char* kOutputMarker = ".instamap.json";

/// State of the instamap output in `dir`: "" when there is no marker, else the
/// marker's state ("running", "complete", "interrupted"); throws InputError
/// when the marker exists but is not readable or of another kind.
std::string outputState(const std::filesystem::path& dir, const std::string& kind);

/// Refuses an output file that is one of `inputs` or lies inside an input folder.
void checkOutputFile(const std::filesystem::path& file, const std::vector<std::filesystem::path>& inputs);

/// True when `inner` is `outer` or lies below it (both made absolute and canonical
/// as far as they exist).
bool isWithin(const std::filesystem::path& inner, const std::filesystem::path& outer);

}  // namespace instamap::io
