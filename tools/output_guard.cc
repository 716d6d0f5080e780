#include "tools/output_guard.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "core/check.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

// Absolute, normalised, with symbolic links of the existing part resolved.
fs::path Resolved(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) p = fs::absolute(path).lexically_normal();
  std::string s = p.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return fs::path(s);
}

// True if `inner` is `outer` or lies below it.
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin(), o = outer.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

bool MatchesName(const std::string& name, const std::string& pattern) {
  if (pattern == "#") return !name.empty() && name.find_first_not_of("0123456789") == std::string::npos;
  if (pattern.size() > 1 && pattern[0] == '*')
    return name.size() >= pattern.size() - 1 && name.compare(name.size() - (pattern.size() - 1), std::string::npos,
                                                             pattern, 1, std::string::npos) == 0;
  return name == pattern;
}

bool IsOwnName(const std::string& name, const OutputFolderKind& kind) {
  if (name == kMarkerName) return true;
  for (const std::string& p : kind.own_names)
    if (MatchesName(name, p)) return true;
  return false;
}

std::string MarkerText(const OutputFolderKind& kind) { return "psfm " + kind.command + " output\n"; }

bool HasMarker(const fs::path& dir, const OutputFolderKind& kind) {
  return FileStartsWith(dir / kMarkerName, MarkerText(kind));
}

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

// The nearest existing ancestor of `p` must be a folder in which a file can be created (probed
// with a hidden file removed at once: permissions alone say nothing when running as root).
void RequireWritableLocation(const std::string& flag, const std::string& path) {
  fs::path p = fs::absolute(path).lexically_normal();
  std::error_code ec;
  fs::path existing = p;
  while (!existing.empty() && !fs::exists(fs::symlink_status(existing, ec)) && existing != existing.root_path())
    existing = existing.parent_path();
  if (!fs::is_directory(existing, ec))
    throw InputError(flag + " " + path + ": " + Quote(existing) + " is not a folder, so nothing can be created under it");
  static std::atomic<int> counter{0};
  const fs::path probe = existing / (".psfm-probe-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0)
    throw InputError(flag + " " + path + ": cannot write in " + Quote(existing) + ": " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

void CheckNotAnInput(const std::string& flag, const fs::path& out, const std::vector<std::string>& inputs) {
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    if (Resolved(in) == out)
      throw InputError(flag + " " + out.string() + " is also an input (" + in + "); psfm never writes over an input");
  }
}

}  // namespace

void RequireInputFile(const std::string& flag, const std::string& path) {
  std::error_code ec;
  if (path.empty()) throw InputError(flag + ": empty path");
  if (!fs::exists(path, ec)) throw InputError(flag + " " + path + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(flag + " " + path + ": is a folder, a file is expected");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(flag + " " + path + ": cannot be read: " + std::strerror(errno));
}

void RequireInputFolder(const std::string& flag, const std::string& path) {
  std::error_code ec;
  if (path.empty()) throw InputError(flag + ": empty path");
  if (!fs::exists(path, ec)) throw InputError(flag + " " + path + ": no such folder");
  if (!fs::is_directory(path, ec)) throw InputError(flag + " " + path + ": is not a folder");
  fs::directory_iterator it(path, ec);
  if (ec) throw InputError(flag + " " + path + ": cannot be read: " + ec.message());
}

void CheckOutputFolder(const std::string& flag, const std::string& dir, const OutputFolderKind& kind,
                       const std::vector<std::string>& inputs) {
  if (dir.empty()) throw InputError(flag + ": empty path");
  const fs::path out = Resolved(dir);
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    const fs::path input = Resolved(in);
    if (input == out)
      throw InputError(flag + " " + dir + " is also an input (" + in + "); psfm never writes over an input");
    if (IsWithin(out, input))
      throw InputError(flag + " " + dir + " lies inside the input " + in + "; psfm never writes into an input");
    if (IsWithin(input, out)) {
      const std::string first = input.lexically_relative(out).begin()->string();
      if (kind.replaced_whole || IsOwnName(first, kind))
        throw InputError(flag + " " + dir + " holds the input " + in + ", which psfm " + kind.command +
                         " would replace; choose another output folder");
    }
  }
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(out, ec);
  if (!fs::exists(status)) {
    RequireWritableLocation(flag, dir);
    return;
  }
  if (!fs::is_directory(fs::status(out, ec)))
    throw InputError(flag + " " + dir + " exists and is not a folder; psfm " + kind.command +
                     " writes a folder there and does not replace other files");
  std::vector<std::string> foreign;
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(out, ec)) {
    names.push_back(e.path().filename().string());
    if (!IsOwnName(names.back(), kind)) foreign.push_back(names.back());
  }
  if (ec) throw InputError(flag + " " + dir + ": cannot be read: " + ec.message());
  const bool marked = HasMarker(out, kind);
  bool legacy = !names.empty() && foreign.empty();
  for (const std::string& s : kind.signature)
    if (!fs::exists(out / s, ec)) legacy = false;
  if (!names.empty() && !marked && !legacy) {
    std::string why = fs::exists(out / kMarkerName, ec) ? "it is the output of another psfm command"
                                                        : "it is not an output of psfm " + kind.command;
    throw InputError(flag + " " + dir + " exists and " + why + " (it holds " + Quote(names.front()) +
                     (names.size() > 1 ? " and " + std::to_string(names.size() - 1) + " more" : "") +
                     "); psfm never replaces what it did not write: give a new or empty folder");
  }
  if (kind.replaced_whole && !foreign.empty())
    throw InputError(flag + " " + dir + " holds " + Quote(foreign.front()) + ", which psfm " + kind.command +
                     " did not write; the folder would be replaced as a whole: move that out or give a new folder");
  RequireWritableLocation(flag, dir);
}

void MarkOutputFolder(const std::string& dir, const OutputFolderKind& kind) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError("cannot create the output folder " + dir + ": " + ec.message());
  const fs::path marker = fs::path(dir) / kMarkerName;
  if (FileStartsWith(marker, MarkerText(kind))) return;
  WriteFileAtomically(marker.string(), [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << MarkerText(kind) << "This folder was written by `psfm " << kind.command
        << "`; psfm may replace the files it wrote here.\n";
    if (!out) throw InputError("cannot write " + tmp);
  });
}

void ReplaceOutputFolder(const std::string& partial, const std::string& dir, const OutputFolderKind& kind,
                         const std::vector<std::string>& inputs) {
  CheckOutputFolder("--output", dir, kind, inputs);
  std::error_code ec;
  const fs::path final_dir = fs::absolute(dir).lexically_normal();
  fs::path old;
  if (fs::exists(final_dir, ec)) {
    old = TemporarySibling(final_dir.string());
    fs::rename(final_dir, old, ec);
    if (ec) throw InputError("cannot move the earlier output " + dir + " aside: " + ec.message());
  }
  fs::rename(partial, final_dir, ec);
  if (ec) {
    std::error_code ignored;
    if (!old.empty()) fs::rename(old, final_dir, ignored);
    throw InputError("cannot rename " + partial + " to " + dir + ": " + ec.message());
  }
  // `old` is an empty folder or psfm's own earlier output holding only names it wrote (checked above).
  if (!old.empty()) fs::remove_all(old, ec);
}

std::string TemporarySibling(const std::string& path) {
  static std::atomic<int> counter{0};
  const fs::path p = fs::absolute(path).lexically_normal();
  std::error_code ec;
  for (;;) {
    const fs::path tmp = p.parent_path() / ("." + p.filename().string() + ".psfm-tmp-" + std::to_string(::getpid()) +
                                           "-" + std::to_string(counter++));
    if (!fs::exists(fs::symlink_status(tmp, ec))) return tmp.string();
  }
}

void CheckOutputFile(const std::string& flag, const std::string& path, const std::string& command,
                     const std::function<bool(const fs::path&)>& is_own, const std::vector<std::string>& inputs) {
  if (path.empty()) throw InputError(flag + ": empty path");
  CheckNotAnInput(flag, Resolved(path), inputs);
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path, ec);
  if (!fs::exists(status)) {
    RequireWritableLocation(flag, path);
    return;
  }
  if (fs::is_directory(fs::status(path, ec)))
    throw InputError(flag + " " + path + " is a folder; psfm " + command + " writes a file there");
  if (!fs::is_regular_file(fs::status(path, ec)) || !is_own(path))
    throw InputError(flag + " " + path + " exists and is not an output of psfm " + command +
                     "; psfm never replaces what it did not write: give a new file name");
  RequireWritableLocation(flag, fs::absolute(path).parent_path().string());
}

void WriteFileAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write) {
  const std::string tmp = TemporarySibling(path);
  std::error_code ec;
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

void WriteTextAtomically(const std::string& path, const std::string& text) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError("cannot write '" + tmp + "'");
    out << text;
    out.close();
    if (!out) throw InputError("error while writing '" + tmp + "'");
  });
}

bool FileStartsWith(const fs::path& path, const std::string& prefix) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string head(prefix.size(), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  return in.gcount() == static_cast<std::streamsize>(prefix.size()) && head == prefix;
}

bool IsJsonObjectWithKey(const fs::path& path, const std::string& key) {
  std::ifstream in(path);
  if (!in) return false;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains(key);
}

bool IsSqliteFile(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec) && fs::file_size(path, ec) == 0) return true;
  return FileStartsWith(path, std::string("SQLite format 3\0", 16));
}

}  // namespace psfm::cli
