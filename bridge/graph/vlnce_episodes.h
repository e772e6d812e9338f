#pragma once

// VLN-CE episode files (R2R-CE and RxR-CE; Krantz et al. 2020, read by Habitat's VLN-CE
// datasets): docs/formats.md#vln-ce-episode-files.
//
// A file is one JSON object, gzipped (".json.gz") or plain (".json"):
//   {"episodes": [EPISODE, ...], "instruction_vocab": {...}}   (RxR-CE has no vocab)
// and each EPISODE is
//   {"episode_id": int, "trajectory_id": int, "scene_id": "mp3d/<scan>/<scan>.glb",
//    "start_position": [x, y, z], "start_rotation": [qx, qy, qz, qw],
//    "info": {"geodesic_distance": m}, "goals": [{"position": [x, y, z], "radius": m}],
//    "reference_path": [[x, y, z], ...], "instruction": {"instruction_text": ..., ...}}
// with positions in Habitat's y-up frame H and floor points (where the body stands).
//
// Frames: navbridge's world frame W is Matterport3D's, z up; Habitat's H is y up with
// p_H = (x_W, z_W, -y_W), so p_W = (x_H, -z_H, y_H). The conversion is a permutation and a sign,
// exact in floating point. Headings: an agent at identity rotation looks along -z_H = +y_W, which
// is navbridge heading 0; a rotation by theta about +y_H (counter-clockwise seen from above)
// turns it to navbridge heading -theta, so heading = wrapTwoPi(-theta) and the quaternion of a
// heading h is (0, sin(-h/2), 0, cos(-h/2)). vlnceHeading() reads any unit quaternion by
// turning the forward axis and taking the heading of its horizontal part.
//
// Thread safety: the functions are pure; reading and writing files is not synchronised.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bridge/graph/episodes.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

class NavGraphSet;

/// The instruction of a VLN-CE episode: R2R-CE's {instruction_text, instruction_tokens} or
/// RxR-CE's {instruction_id, language, instruction_text, ...}.
struct VlnceInstruction {
  std::string text;                                 ///< instruction_text.
  std::optional<std::vector<std::int64_t>> tokens;  ///< instruction_tokens, when given.
  std::optional<std::string> instruction_id;        ///< RxR-CE instruction_id, when given.
  std::optional<std::string> language;              ///< RxR-CE language, when given.
  /// Every other member of the instruction object (RxR-CE's annotator_id, edit_distance,
  /// timed_instruction, ...), kept as read and written back unchanged; an object.
  Json extra = Json::object();
};

/// One goal: goals[i] of an episode, W.
struct VlnceGoal {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  double radius_m = 3.0;  ///< the success radius (VLN-CE's 3 m).
};

/// One VLN-CE episode, in navbridge's frame W (metres, z up).
struct VlnceEpisode {
  std::int64_t episode_id = 0;
  std::int64_t trajectory_id = 0;
  std::string scene_id;  ///< as in the file: "mp3d/<scan>/<scan>.glb".
  std::string scan;      ///< the scene file's name without its extension.
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();  ///< floor point of the start, W.
  /// start_rotation as stored, [x, y, z, w], in H; vlnceHeading() gives the navbridge heading.
  std::array<double, 4> start_rotation{0.0, 0.0, 0.0, 1.0};
  std::vector<VlnceGoal> goals;                   ///< at least one (VLN-CE files have one).
  std::vector<Eigen::Vector3d> reference_path_W;  ///< floor points, start to goal, W.
  std::optional<double> geodesic_distance_m;      ///< info.geodesic_distance, when given.
  Json info_extra = Json::object();               ///< the other members of `info`, kept as read.
  VlnceInstruction instruction;
  /// Members of the episode object navbridge does not use (Habitat's scene_dataset_config,
  /// ...), kept as read and written back unchanged; an object.
  Json extra = Json::object();
};

/// Member-wise equality (exact: numbers compare with ==).
bool operator==(const VlnceInstruction& a, const VlnceInstruction& b);
bool operator==(const VlnceEpisode& a, const VlnceEpisode& b);
inline bool operator!=(const VlnceEpisode& a, const VlnceEpisode& b) { return !(a == b); }

/// A whole file: its episodes and, for R2R-CE, its instruction_vocab (kept as read; null when
/// the file has none).
struct VlnceEpisodeFile {
  std::vector<VlnceEpisode> episodes;
  Json instruction_vocab;  ///< null, or the file's instruction_vocab object.
};

/// Habitat's H (y up) from navbridge's W (z up): (x, z, -y).
Eigen::Vector3d habitatFromWorld(const Eigen::Vector3d& p_W);
/// W from H: (x, -z, y).
Eigen::Vector3d worldFromHabitat(const Eigen::Vector3d& p_H);

/// The navbridge heading (radians in [0, 2pi), 0 = +y_W, clockwise seen from above) an agent
/// with this start_rotation ([x, y, z, w], any non-zero norm: it is normalised) looks along.
/// The rotation must not point the forward axis straight up or down (NAVBRIDGE_CHECK).
double vlnceHeading(const std::array<double, 4>& rotation_xyzw);
/// The start_rotation of a navbridge heading: a rotation by -heading about +y_H.
std::array<double, 4> vlnceRotation(double heading_rad);

/// The scan of a scene_id: its file name without the extension ("mp3d/X/X.glb" -> "X").
/// Throws InputError(source, field) when that is empty.
std::string scanOfSceneId(const std::string& scene_id, const std::string& source,
                          const std::string& field);

/// Reads a VLN-CE episode file (".gz" decompressed). A missing or ill-typed field, an empty
/// goals list, a non-positive radius, a zero quaternion, a scene_id with no file name or an
/// episode_id given twice is an InputError naming the file, the episode ("episodes[12]") and
/// the field. A file with no episodes is an error. Members navbridge does not use are kept
/// (VlnceEpisode::extra, VlnceInstruction::extra, info_extra).
VlnceEpisodeFile loadVlnceEpisodes(const std::string& path);
/// The same from JSON text already in memory; `source` names it in messages.
VlnceEpisodeFile parseVlnceEpisodes(const std::string& text, const std::string& source);

/// The JSON text of a file (no indentation; numbers with round-trip precision, so that
/// parseVlnceEpisodes gives back exactly these episodes).
std::string vlnceEpisodesJson(const VlnceEpisodeFile& file);
/// Writes the file, gzipped when `path` ends in ".gz". Throws InputError naming `path` when it
/// cannot be written.
void writeVlnceEpisodes(const VlnceEpisodeFile& file, const std::string& path);

/// Habitat's instruction tokenizer (habitat.datasets.utils.tokenize, which R2R-CE's tokens come
/// from): lower-cased (ASCII), "'s" split off as its own word, "," and "?" removed, then split
/// at runs of characters that are not word characters or '-' ([^\w-]+; bytes of multi-byte
/// UTF-8 count as word characters), keeping those runs, stripped of white space, as tokens
/// when anything is left ("walk. turn" -> "walk", ".", "turn").
std::vector<std::string> tokenizeInstruction(const std::string& text);

/// The number of instruction_tokens R2R-CE episodes carry (padded with kVlncePadIndex).
constexpr std::size_t kVlnceTokenCount = 200;
constexpr std::int64_t kVlncePadIndex = 0;  ///< "<pad>"
constexpr std::int64_t kVlnceUnkIndex = 1;  ///< "<unk>"

/// An instruction_vocab for these instructions, as Habitat's VocabDict serialises: word_list
/// ("<pad>", "<unk>", "<s>", "</s>", then every token of the texts in byte order),
/// word2idx_dict and stoi (word -> index), itos (= word_list), num_vocab, UNK_INDEX 1,
/// PAD_INDEX 0.
Json instructionVocab(const std::vector<std::string>& texts);

/// The instruction_tokens of `text` with `vocab` (instructionVocab's, or a file's with a
/// word_list): the index of each token (UNK_INDEX for words it lacks), cut or padded with
/// PAD_INDEX to `count` tokens.
std::vector<std::int64_t> instructionTokens(const std::string& text, const Json& vocab,
                                            std::size_t count = kVlnceTokenCount);

/// The VLN-CE episodes in `text` when it is a VLN-CE episode file (one JSON object with an
/// "episodes" member; then parsed as parseVlnceEpisodes does, with its errors), else nullopt
/// (an R2R array, RxR JSON Lines, anything else: for the other readers).
std::optional<VlnceEpisodeFile> vlnceEpisodesIn(const std::string& text, const std::string& source);

/// Graph episodes of VLN-CE episodes, for agents on the navigation graph (`navbridge eval
/// --episodes FILE.json.gz`): the start is the included node whose floor point is nearest (in
/// 3-D) to start_position, the goal the one nearest to the reference path's end (goals[0] when
/// the path is empty), the reference path the graph's shortest path between them; heading from
/// start_rotation; instr_id the instruction_id when there is one, else the episode_id; path_id
/// the trajectory_id; distance_m info.geodesic_distance; goal_position goals[0]'s position (the
/// continuous metrics score against it); field "episodes[i]". Throws
/// InputError(source, "episodes[i]...") for a scan that is not loaded or a goal node the start
/// node cannot reach on the graph.
std::vector<Episode> graphEpisodesFromVlnce(const VlnceEpisodeFile& file, const NavGraphSet& graphs,
                                            const std::string& source);

/// Whether `path` reads as a VLN-CE episode file (for output-file replacement checks).
bool isVlnceEpisodeFile(const std::string& path);

}  // namespace navbridge::bridge
