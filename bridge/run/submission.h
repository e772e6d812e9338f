#pragma once

// The R2R submission of an eval run (`navbridge export-submission RUN --out FILE`): the format
// `navbridge score --predictions` and `navbridge validate --predictions` read (docs/formats.md,
// "Submissions"), from the localised discrete paths of RUN/episodes.jsonl.
//
// Thread safety: none needed; the functions read their arguments and the run folder.

#include <string>
#include <vector>

#include "bridge/episode/record.h"

namespace navbridge::bridge {

/// The submission of `records`, in their order: a JSON array of {"instr_id", "trajectory":
/// [[viewpoint, heading_rad, elevation_rad], ...]}, one entry per element of discrete_path (the
/// start node first, then the node each action was localised at, repeats kept). The heading is
/// the body's true heading (docs/conventions.md) at the start and at the end of each action,
/// from the record's trajectory; the elevation is 0 (the body's camera does not tilt). Ends
/// with a newline.
std::string submissionJson(const std::vector<EpisodeRecord>& records);

/// Writes the submission of RUN_DIR/episodes.jsonl to `out_file` (atomically: a new file, then
/// renamed) and returns how many trajectories it holds. An existing `out_file` is replaced only
/// when it is itself a submission (loadPredictions reads it); anything else is an InputError
/// naming it, and the file is left as it was. InputError naming the file, too, for a folder that
/// is no eval run or a malformed record.
int exportSubmission(const std::string& run_dir, const std::string& out_file);

}  // namespace navbridge::bridge
