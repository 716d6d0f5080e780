// Guards of the psfm command line for what it reads and writes (one helper for every command):
//
//  - every input file or folder named on the command line is checked before the first stage runs;
//  - an output that exists and is not psfm's own earlier output of the same command is refused
//    (InputError, exit 2): psfm only ever replaces what it wrote itself, never deletes a folder it
//    did not create and never writes over or around an input;
//  - an output under a regular file or in a folder that cannot be written is refused up front,
//    before hours of work, not when the result is written;
//  - outputs are written under temporary names next to their final place and renamed.
//
// An output folder written by psfm holds a marker file (kMarkerName) naming the command. A folder
// without it (written by an older psfm) is recognised as the command's own only if it holds nothing
// but the names that command writes, including all of its `signature` names.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace psfm::cli {

inline constexpr const char* kMarkerName = ".psfm-output";

// What one command writes into an output folder.
struct OutputFolderKind {
  std::string command;                 // e.g. "map": named in messages and in the marker
  std::vector<std::string> own_names;  // entries it writes: exact names, "#" (a decimal number), "*.ext"
  std::vector<std::string> signature;  // names an older output without marker must all hold
  bool replaced_whole = false;         // the folder is swapped for a new one (nothing else may be in it)
};

// An input named by `flag` (e.g. "--database"): exists, is a regular file / a folder, is readable.
void RequireInputFile(const std::string& flag, const std::string& path);
void RequireInputFolder(const std::string& flag, const std::string& path);

// Throws InputError unless `dir` may be written as an output folder of `kind`: it does not exist
// and can be created (its nearest existing ancestor is a writable folder), or it is an empty
// folder, or psfm's own earlier output of the same command (then, if kind.replaced_whole, with
// nothing else in it). No input may be `dir`, lie around it, or (kind.replaced_whole) inside it,
// or lie at or under one of the names the command writes.
void CheckOutputFolder(const std::string& flag, const std::string& dir, const OutputFolderKind& kind,
                       const std::vector<std::string>& inputs);

// Creates `dir` if needed and writes the marker of `kind` into it (atomically).
void MarkOutputFolder(const std::string& dir, const OutputFolderKind& kind);

// Replaces the output folder `dir` by the finished folder `partial` (which holds the marker):
// `dir` is checked again (it may have changed during a long run); an earlier own output is removed
// only after the new one is in place.
void ReplaceOutputFolder(const std::string& partial, const std::string& dir, const OutputFolderKind& kind,
                         const std::vector<std::string>& inputs);

// A fresh temporary path next to `path` (same folder, hidden, with the process id), not existing.
std::string TemporarySibling(const std::string& path);

// Throws InputError unless `path` may be written as an output file of `command`: it does not exist
// and its folder can be written, or it is a regular file that is_own() recognises as this command's
// earlier output. It must not be one of the inputs.
void CheckOutputFile(const std::string& flag, const std::string& path, const std::string& command,
                     const std::function<bool(const std::filesystem::path&)>& is_own,
                     const std::vector<std::string>& inputs);

// Calls write(tmp) for a temporary sibling of `path`, then renames it to `path` (removing the
// temporary file if write throws).
void WriteFileAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write);

// Writes `text` to `path` through a temporary sibling.
void WriteTextAtomically(const std::string& path, const std::string& text);

// Recognisers for CheckOutputFile.
bool FileStartsWith(const std::filesystem::path& path, const std::string& prefix);
bool IsJsonObjectWithKey(const std::filesystem::path& path, const std::string& key);
bool IsSqliteFile(const std::filesystem::path& path);  // SQLite header, or an empty file

}  // namespace psfm::cli
