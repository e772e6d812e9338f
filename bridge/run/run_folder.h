#pragma once

// The files of a run folder: episodes.jsonl read back, recovered after a kill, rewritten in
// instruction-id order (docs/eval.md). Not thread-safe for one folder.

#include <map>
#include <set>
#include <string>

namespace navbridge::bridge {

/// Keeps the complete, parseable lines of an existing episodes.jsonl at `path` (a kill can leave
/// a cut line at the end) and returns the instruction ids they hold; no file: none.
std::set<std::string> recoverRun(const std::string& path);

/// Adds the complete lines of the episodes.jsonl at `path` to `lines`, keyed by instruction id
/// (a later duplicate of an identical line is dropped; a conflicting one is an InputError
/// naming the file and line).
void readRecordLines(const std::string& path, std::map<std::string, std::string>& lines);

/// Rewrites `path` with `lines` in instruction-id order, atomically (write, then rename), so a
/// finished run's file does not depend on the number of threads, shards or restarts.
void writeSortedRecords(const std::string& path, const std::map<std::string, std::string>& lines);

}  // namespace navbridge::bridge
