#pragma once
// All-or-nothing output files (docs/formats.md#outputs): every writer of the project writes
// through write_atomically, so a run that fails, is killed or fills the disk leaves the
// previous file as it was instead of a half-written one.
#include <functional>
#include <string>

namespace pt {

// Calls write(temporary) with a path in the same folder as `path` that keeps its extension
// (encoders choose the format by it: "DIR/.NAME.tmp-PID-N.EXT") and renames it over `path`
// (atomic on POSIX file systems: a reader sees the old file or the new one, also when the
// process is killed). No fsync: this guards against failed and killed runs, not power loss.
// If `write` throws or the rename fails, the temporary is removed, `path` is untouched and the
// error propagates (pt::Error IO naming `path`). The folder must exist.
void write_atomically(const std::string& path, const std::function<void(const std::string& temporary)>& write);

// The same for bytes already in memory.
void write_file_atomically(const std::string& path, const void* data, size_t size);

// Appends one line (a newline is added) to a log such as frames.jsonl with a single write; if
// the write fails part-way (a full disk) the file is cut back to its previous length, so a
// reader never sees half a line. pt::Error IO naming `path` when it cannot.
void append_line(const std::string& path, const std::string& line);

}  // namespace pt
