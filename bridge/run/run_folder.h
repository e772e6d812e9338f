#pragma once

// The files of a run folder: episodes.jsonl read back, recovered after a kill, rewritten in
// instruction-id order (docs/eval.md); the lock that makes one process at a time its owner, and
// run.json, the settings the run started with, that a resume must repeat. Not thread-safe for
// one folder: one process owns a folder (RunFolderLock), and within it one thread writes.

#include <map>
#include <set>
#include <string>

namespace navbridge::bridge {

struct EvalOptions;

/// Owns the run folder `dir` (created when missing) for this object's life: an exclusive
/// flock on DIR/.lock, which holds the owner's pid. A second process (or a second lock in this
/// process) is refused at once with an InputError naming the folder and the holder's pid. The
/// lock ends with the object or with the process (a kill included); the file stays. The lock's
/// descriptor is not inherited by programs the run starts (cmd: agents).
class RunFolderLock {
 public:
  explicit RunFolderLock(const std::string& dir);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

 private:
  int fd_ = -1;
};

/// Throws InputError naming the entry when a file a run writes in `dir` (episodes.jsonl,
/// summary.json, run.json, their temporaries, .lock) is a symbolic link: writing through it
/// would change a file the run did not create.
void refuseSymlinkedRunFiles(const std::string& dir);

/// What decides a run's records, by name (mode, agent, robot, seed, noise, max_actions, shard,
/// and EvalOptions::inputs: episode files and sets, worlds, planner, controller and render
/// settings), as run.json holds them. An empty value is an absent setting.
using RunSettings = std::map<std::string, std::string>;

/// The settings of a run with `options`.
RunSettings runSettings(const EvalOptions& options);

/// Writes DIR/run.json atomically.
void writeRunSettings(const std::string& dir, const RunSettings& settings);

/// Checks that a resume into `dir` has the settings the run started with: those of
/// DIR/run.json, or, for a folder from before run.json, the fields of DIR/summary.json (mode,
/// agent, robot, seed, noise). Throws InputError naming the file, the field and both values for
/// a difference, and for a folder with records but neither file. A folder without records or
/// settings is a fresh run.
void checkResumeSettings(const std::string& dir, const RunSettings& settings);

/// For `merge`: throws InputError naming the run.json files and the field when two runs'
/// settings (but their shards) differ; runs without run.json are not compared here.
void checkSameRunSettings(const std::string& run_json, const RunSettings& a,
                          const std::string& other_run_json, const RunSettings& b);

/// Reads DIR/run.json; false when there is none.
bool readRunSettings(const std::string& dir, RunSettings& settings);

/// Recovers the episodes.jsonl at `path` for a resume and returns the instruction ids it holds
/// (no file: none). Every complete line is kept; only a last line cut short by a kill (no
/// newline, not a whole record) is dropped, and blank lines are ignored. Any other line that
/// is not an episode record is an InputError naming the file and line ("not an episode record
/// of a navbridge run"), and the file is left as it was.
std::set<std::string> recoverRun(const std::string& path);

/// Adds the complete lines of the episodes.jsonl at `path` to `lines`, keyed by instruction id
/// (a later duplicate of an identical line is dropped; a conflicting one is an InputError
/// naming the file and line).
void readRecordLines(const std::string& path, std::map<std::string, std::string>& lines);

/// Rewrites `path` with `lines` in instruction-id order, atomically (write, then rename), so a
/// finished run's file does not depend on the number of threads, shards or restarts.
void writeSortedRecords(const std::string& path, const std::map<std::string, std::string>& lines);

/// For output commands that create a folder (merge --out): throws InputError naming `option`
/// and `dir` when `dir` is a symbolic link, a file, or a folder that is not empty, so that
/// nothing they did not create is replaced.
void requireNewOutputFolder(const std::string& dir, const std::string& option);

}  // namespace navbridge::bridge
