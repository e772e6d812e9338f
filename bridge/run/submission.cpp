#include "bridge/run/submission.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "bridge/graph/episodes.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

namespace {

// The record's trajectory is sampled every 0.25 s and at every action's end, so the sample of
// an action's end is the first one at or after the actions' summed durations; a teleport
// action takes no time, so each action moves on by at least one sample.
std::vector<double> headingsOf(const EpisodeRecord& r) {
  std::vector<double> out;
  const std::size_t n = r.discrete_path.size();
  if (n == 0) return out;
  const auto& t = r.trajectory;
  out.push_back(t.empty() ? 0.0 : t.front().heading_rad);
  std::size_t at = 0;
  double end_s = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    if (i - 1 < r.actions.size()) end_s += r.actions[i - 1].sim_time_s;
    if (!t.empty()) {
      std::size_t k = std::min(at + 1, t.size() - 1);
      while (k + 1 < t.size() && t[k].t_s < end_s - 1e-6) ++k;
      at = k;
    }
    out.push_back(t.empty() ? 0.0 : t[at].heading_rad);
  }
  return out;
}

}  // namespace

std::string submissionJson(const std::vector<EpisodeRecord>& records) {
  // One episode a line: readable, and diffable between runs.
  std::string out = "[";
  for (const EpisodeRecord& r : records) {
    const std::vector<double> headings = headingsOf(r);
    Json trajectory = Json::array();
    for (std::size_t i = 0; i < r.discrete_path.size(); ++i)
      trajectory.push_back({r.discrete_path[i], headings[i], 0.0});
    const Json entry = {{"instr_id", r.instr_id}, {"trajectory", std::move(trajectory)}};
    out += (out.size() > 1 ? ",\n " : "\n ") + entry.dump();
  }
  return out + "\n]\n";
}

int exportSubmission(const std::string& run_dir, const std::string& out_file) {
  const fs::path jsonl = fs::path(run_dir) / "episodes.jsonl";
  if (!fs::is_regular_file(jsonl)) {
    throw InputError(
        jsonl.string(), "",
        "not found: export-submission reads an eval run folder (navbridge eval --out)");
  }
  const std::vector<EpisodeRecord> records = readRecordFile(jsonl.string());
  std::error_code ec;
  if (fs::exists(fs::symlink_status(out_file, ec))) {
    bool submission = fs::is_regular_file(fs::symlink_status(out_file, ec));
    if (submission) {
      try {
        loadPredictions(out_file);
      } catch (const InputError&) {
        submission = false;
      }
    }
    if (!submission) {
      throw InputError(out_file, "",
                       "exists and is not an R2R submission: it is not replaced (remove it, or "
                       "give another --out)");
    }
  }
  const std::string tmp = out_file + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << submissionJson(records);
    f.close();
    if (!f) throw InputError(tmp, "", "cannot write the file");
  }
  fs::rename(tmp, out_file, ec);
  if (ec) throw InputError(out_file, "", "cannot write the file: " + ec.message());
  return static_cast<int>(records.size());
}

}  // namespace navbridge::bridge
