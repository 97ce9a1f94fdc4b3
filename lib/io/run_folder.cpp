#include "instamap/io/run_folder.hpp"

#include "instamap/core/error.hpp"
#include "instamap/util/json.hpp"

namespace fs = std::filesystem;

namespace instamap::io {
namespace {

fs::path normalised(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) c = fs::absolute(p).lexically_normal();
  // weakly_canonical keeps a trailing separator as an empty last element.
  if (!c.empty() && c.filename().empty()) c = c.parent_path();
  return c;
}

bool isTempFile(const std::string& name) { return name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos; }

void removeOrThrow(const fs::path& p, bool tree) {
  std::error_code ec;
  if (tree) {
    fs::remove_all(p, ec);
  } else {
    fs::remove(p, ec);
  }
  if (ec) throw InputError(p, "cannot remove the earlier output: " + ec.message());
}

OutputLayout layoutFromMarker(const json::Value& doc, const fs::path& marker) {
  OutputLayout l;
  try {
    l.kind = doc.stringAt("instamap");
    l.files = doc.stringsAt("files");
    for (const auto& f : doc.arrayAt("folders")) l.folders.emplace_back(f.stringAt("name"), f.stringAt("extension"));
    l.trees = doc.stringsAt("trees");
  } catch (const std::runtime_error& e) {
    throw InputError(marker, std::string("not an instamap output marker: ") + e.what());
  }
  // Owned names are plain names inside the folder: never a path that leaves it.
  auto plain = [&](const std::string& n) {
    const fs::path p(n);
    if (n.empty() || p.has_parent_path() || n == "." || n == ".." || p.is_absolute()) {
      throw InputError(marker, "owned name '" + n + "' is not a plain file name");
    }
  };
  for (const auto& f : l.files) plain(f);
  for (const auto& [n, ext] : l.folders) plain(n);
  for (const auto& t : l.trees) plain(t);
  return l;
}

/// Removes what an earlier output owned; anything else in the folder stays.
void removeOwned(const fs::path& dir, const OutputLayout& l) {
  for (const auto& f : l.files) {
    if (fs::is_regular_file(fs::symlink_status(dir / f))) removeOrThrow(dir / f, false);
  }
  for (const auto& [name, ext] : l.folders) {
    const fs::path sub = dir / name;
    if (!fs::is_directory(fs::symlink_status(sub))) continue;
    for (const auto& e : fs::directory_iterator(sub)) {
      const std::string n = e.path().filename().string();
      if (e.is_regular_file() && (e.path().extension() == ext || isTempFile(n))) removeOrThrow(e.path(), false);
    }
    std::error_code ec;
    if (fs::is_empty(sub, ec)) removeOrThrow(sub, false);
  }
  for (const auto& t : l.trees) {
    if (fs::is_directory(fs::symlink_status(dir / t))) removeOrThrow(dir / t, true);
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && isTempFile(e.path().filename().string())) removeOrThrow(e.path(), false);
  }
}

json::Value markerJson(const OutputLayout& l, const std::string& state) {
  json::Value doc;
  doc.set("instamap", l.kind);
  doc.set("state", state);
  json::Array files, folders, trees;
  for (const auto& f : l.files) files.emplace_back(f);
  for (const auto& [n, ext] : l.folders) {
    json::Value f;
    f.set("name", n);
    f.set("extension", ext);
    folders.push_back(f);
  }
  for (const auto& t : l.trees) trees.emplace_back(t);
  doc.set("files", files);
  doc.set("folders", folders);
  doc.set("trees", trees);
  doc.set("note", "written by instamap: the files, folders and trees listed here belong to this output and are "
                  "removed when it is replaced (--overwrite); nothing else in this folder is touched");
  return doc;
}

}  // namespace

OutputLayout runLayout() {
  return {"run",
          {"trajectory.txt", "trajectory_final.txt", "map.ply", "report.json", "frame_times.csv", "instances.json", "map_instances.ply",
           "map_rgb.png", "map_instances.png", "report.html", "view.html"},
          {{"masks", ".png"}, {"objects", ".ply"}},
          {}};
}

OutputLayout demoLayout() { return {"demo", {"trajectory.png"}, {}, {"synthetic", "run"}, ""}; }

OutputLayout sequenceLayout() {
  return {"sequence",
          {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt", "camera.txt", "instances.json", "stretches.txt"},
          {},
          {"rgb", "depth", "labels", "models", "predictions"},
          ""};
}

bool isWithin(const fs::path& inner, const fs::path& outer) {
  const fs::path a = normalised(inner), b = normalised(outer);
  auto ia = a.begin();
  for (auto ib = b.begin(); ib != b.end(); ++ib, ++ia) {
    if (ia == a.end() || *ia != *ib) return false;
  }
  return true;
}

void checkOutputFile(const fs::path& file, const std::vector<fs::path>& inputs) {
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    if (isWithin(file, in)) {
      const bool same = normalised(file) == normalised(in);
      throw InputError(file, same ? "is an input of this command; refusing to overwrite it"
                                  : "lies inside the input folder " + in.string() + "; refusing to write there");
    }
  }
}

std::string outputState(const fs::path& dir, const std::string& kind) {
  const fs::path marker = dir / kOutputMarker;
  if (!fs::exists(marker)) return "";
  const json::Value doc = json::parseFile(marker);
  const OutputLayout l = layoutFromMarker(doc, marker);
  if (l.kind != kind) throw InputError(dir, "holds an instamap '" + l.kind + "' output, not a '" + kind + "' output");
  try {
    return doc.stringAt("state");
  } catch (const std::runtime_error& e) {
    throw InputError(marker, e.what());
  }
}

OutputFolder OutputFolder::prepare(const fs::path& dir, const OutputLayout& layout, const std::vector<fs::path>& inputs,
                                   bool replace) {
  if (dir.empty()) throw InputError("output folder: empty path");
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    if (isWithin(dir, in)) {
      throw InputError(dir, normalised(dir) == normalised(in)
                                ? "is the input " + in.string() + "; write the output to another folder"
                                : "lies inside the input " + in.string() + "; write the output elsewhere");
    }
    if (isWithin(in, dir)) throw InputError(dir, "contains the input " + in.string() + "; write the output elsewhere");
  }
  std::error_code ec;
  const auto st = fs::symlink_status(dir, ec);
  if (fs::exists(st) && !fs::is_directory(fs::status(dir, ec))) throw InputError(dir, "exists and is not a folder");
  if (!fs::exists(st)) {
    fs::create_directories(dir, ec);
    if (ec) throw InputError(dir, "cannot create folder: " + ec.message());
  } else if (!fs::is_empty(dir, ec)) {
    const fs::path marker = dir / kOutputMarker;
    if (!fs::exists(marker)) {
      throw InputError(dir, "is not empty and holds no instamap " + layout.kind +
                                " output; choose a new or empty folder (nothing was written)");
    }
    const OutputLayout earlier = layoutFromMarker(json::parseFile(marker), marker);
    if (earlier.kind != layout.kind) {
      throw InputError(dir, "holds an instamap '" + earlier.kind + "' output; choose another folder (nothing was written)");
    }
    if (!replace) {
      throw InputError(dir, "holds an earlier instamap " + layout.kind + " output; " +
                                (layout.replace_option.empty() ? std::string("choose a new or empty folder")
                                                               : "pass " + layout.replace_option +
                                                                     " to replace it, or choose another folder") +
                                " (nothing was written)");
    }
    removeOwned(dir, earlier);
  }
  OutputFolder f(dir, layout);
  f.writeMarker("running");
  return f;
}

void OutputFolder::writeMarker(const std::string& state) const { json::writeFile(dir_ / kOutputMarker, markerJson(layout_, state)); }

void OutputFolder::finish(bool interrupted) { writeMarker(interrupted ? "interrupted" : "complete"); }

}  // namespace instamap::io
