// Files that a crash never leaves half-written: every output file is written to
// a temporary name in its folder, flushed and renamed into place, and the folder
// is flushed after it, so a reader sees the old file or the new one.
#pragma once

#include <string>

namespace scaratune {

// Writes `content` to `path` atomically (temporary file, fsync, rename, fsync
// of the folder). Throws std::runtime_error on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

// Fsyncs the folder holding `path`, so that a file created or renamed in it
// survives a crash. Errors are ignored (best effort).
void FsyncFolderOf(const std::string& path);

// Creates the folder (and parents) if missing. Throws on failure.
void EnsureDirectory(const std::string& path);

// Fsyncs the folder `dir` itself (best effort, as FsyncFolderOf).
void FsyncFolder(const std::string& dir);

// The folder part of a path ("." for a bare name) and the name part.
std::string Dirname(const std::string& path);
std::string Basename(const std::string& path);

// `path` as given in the file `file`: relative to that file's folder (as given if
// absolute, or if `file` has no folder part). Study files' data and robot paths and
// regression files' spec paths.
std::string PathBeside(const std::string& file, const std::string& path);

// The inverse: `path` (absolute, or relative to the working folder) relative
// to `file`'s folder, through ".." where needed, so that PathBeside(file,
// result) opens the same file (both folders with their symbolic links
// resolved, as the kernel walks ".."; absolute when no relative path exists).
// For a study written to another folder than its own (tune's best_spec.json).
std::string PathFrom(const std::string& file, const std::string& path);

}  // namespace scaratune
