#pragma once

// Feature files in the two layouts VLN codebases read (docs/features.md):
//
// - TSV (EnvDrop, Recurrent-VLN-BERT, Matterport3D's ResNet-152-imagenet.tsv): one line per
//   node, no header, tab-separated fields scanId, viewpointId, image_w, image_h, vfov, features;
//   features is standard base64 (with padding) of the 36 x D float32 array, row-major (row =
//   view index), little-endian. Lines end with "\n".
// - HDF5 (HAMT, DUET): one dataset per node named "<scan>_<viewpoint>" at the root, shape
//   (36, D), float32 little-endian, with attributes scanId, viewpointId (strings), image_w,
//   image_h (int), vfov (double); the root has attributes navbridge_features (the layout
//   version, 1), extractor (string) and at ("node" or "body"). Only when navbridge was built with
//   HDF5 (hdf5Supported()).
//
// Writers write to PATH.tmp and rename it onto PATH on close(), so a failed export leaves no
// half-written file under the name; an existing PATH.tmp is refused (InputError), never replaced.
// Readers throw InputError naming the file and line or key.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bridge/episode/observations.h"
#include "bridge/features/feature_export.h"
#include "sim/core/base64.h"

namespace navbridge::bridge {

enum class FeatureFormat { kTsv, kHdf5 };

/// "tsv" or "hdf5".
const char* featureFormatName(FeatureFormat format);
/// Parses "tsv" or "hdf5"; InputError naming `source` otherwise.
FeatureFormat parseFeatureFormat(const std::string& text, const std::string& source);
/// Whether this build can read and write HDF5 feature files.
bool hdf5Supported();

/// What every node of a file shares.
struct FeatureFileInfo {
  int image_w = 0;
  int image_h = 0;
  double vfov_deg = 0.0;
  int size = 0;           ///< D, floats per view.
  std::string extractor;  ///< HDF5 only (TSV has no place for it); empty when unknown.
  std::string at;         ///< HDF5 only: "node" or "body"; empty when unknown.
};

/// Writes nodes one at a time, in the order given (the file's order).
class FeatureWriter {
 public:
  virtual ~FeatureWriter() = default;
  /// Appends one node; its values must hold 36 * info.size floats. InputError for a key written
  /// before (two worlds with the same scan id).
  virtual void add(const NodeFeatures& node) = 0;
  /// Finishes the file and moves it onto its path. Without close() the temporary is removed.
  virtual void close() = 0;
};

/// A writer of `format` for `path`. InputError naming `path` when it cannot be created, or for
/// kHdf5 in a build without HDF5.
std::unique_ptr<FeatureWriter> makeFeatureWriter(FeatureFormat format, const std::string& path,
                                                 const FeatureFileInfo& info);

/// A whole file read back, nodes in file order.
struct FeatureFile {
  FeatureFileInfo info;
  std::vector<NodeFeatures> nodes;
};
FeatureFile readFeaturesTsv(const std::string& path);
FeatureFile readFeaturesHdf5(const std::string& path);

/// A feature file (HDF5 when it reads as one, else TSV) as the FeatureLookup of
/// `--observations lookup` (bridge/episode/observations.h); InputError naming `option` and the
/// file when it cannot be read, holds no node, or is HDF5 in a build without HDF5.
std::shared_ptr<const FeatureLookup> loadFeatureLookup(const std::string& path,
                                                       const std::string& option = "--feature-file",
                                                       FeatureFileInfo* info = nullptr);

/// Whether `path` reads as a feature file of `format` (what `navbridge features` may replace).
bool isFeatureFile(FeatureFormat format, const std::string& path);

// Base64 and float32 bytes live in sim/core/base64.h (the agent protocol uses them too).
using navbridge::base64Decode;
using navbridge::base64Encode;
using navbridge::float32LittleEndian;
using navbridge::floatsFromLittleEndian;

}  // namespace navbridge::bridge
