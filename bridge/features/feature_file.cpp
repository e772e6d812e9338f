#include "bridge/features/feature_file.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "sim/core/base64.h"
#include "sim/core/error.h"
#include "sim/render/render.h"

#if NAVBRIDGE_WITH_HDF5
#include <hdf5.h>
#endif

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

// MatterSim's readers parse vfov with int(): an integral field of view is written without a
// decimal point ("60"), any other in the shortest form that reads back exactly.
std::string formatVfov(double vfov_deg) {
  if (std::floor(vfov_deg) == vfov_deg && std::abs(vfov_deg) < 1e9) {
    return fmt::format("{}", static_cast<long long>(vfov_deg));
  }
  return fmt::format("{}", vfov_deg);
}

std::vector<std::string> splitTabs(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    fields.push_back(
        line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) return fields;
    start = tab + 1;
  }
}

int parsePositiveInt(const std::string& text, const std::string& source, const std::string& field) {
  try {
    std::size_t used = 0;
    const long v = std::stol(text, &used);
    if (used == text.size() && v > 0 && v < (1L << 30)) return static_cast<int>(v);
  } catch (const std::exception&) {
  }
  throw InputError(source, field, "expected a positive integer, got '" + text + "'");
}

// One TSV line as a node: fills `info` from it (or checks it against `info` when
// info.size > 0). `source` names the file and line for messages.
NodeFeatures parseTsvLine(const std::string& line, const std::string& source,
                          FeatureFileInfo& info) {
  const std::vector<std::string> f = splitTabs(line);
  if (f.size() != 6) {
    throw InputError(source, "",
                     fmt::format("expected 6 tab-separated fields (scanId, viewpointId, image_w, "
                                 "image_h, vfov, features), got {}",
                                 f.size()));
  }
  if (f[0].empty() || f[1].empty()) throw InputError(source, "", "empty scanId or viewpointId");
  const int w = parsePositiveInt(f[2], source, "image_w");
  const int h = parsePositiveInt(f[3], source, "image_h");
  double vfov = 0.0;
  try {
    std::size_t used = 0;
    vfov = std::stod(f[4], &used);
    if (used != f[4].size() || !(vfov > 0.0 && vfov < 180.0)) throw std::invalid_argument(f[4]);
  } catch (const std::exception&) {
    throw InputError(source, "vfov", "expected degrees in (0, 180), got '" + f[4] + "'");
  }
  const auto bytes = base64Decode(f[5]);
  if (!bytes) throw InputError(source, "features", "not padded standard base64");
  auto values = floatsFromLittleEndian(*bytes);
  if (!values || values->empty() || values->size() % sim::kPanoramaViews != 0) {
    throw InputError(source, "features",
                     fmt::format("expected 36 x D float32 values, got {} bytes", bytes->size()));
  }
  const int size = static_cast<int>(values->size() / sim::kPanoramaViews);
  if (info.size == 0) {
    info.image_w = w;
    info.image_h = h;
    info.vfov_deg = vfov;
    info.size = size;
  } else if (info.image_w != w || info.image_h != h || info.vfov_deg != vfov || info.size != size) {
    throw InputError(
        source, "",
        fmt::format("{}x{}, vfov {}, D = {} differs from the first line's {}x{}, "
                    "vfov {}, D = {}",
                    w, h, vfov, size, info.image_w, info.image_h, info.vfov_deg, info.size));
  }
  return {f[0], f[1], std::move(*values)};
}

// The writers' common part: the temporary beside the path, keys seen, the size check.
class WriterBase : public FeatureWriter {
 public:
  WriterBase(const std::string& path, const FeatureFileInfo& info)
      : path_(path), tmp_(path + ".tmp"), info_(info) {
    // The temporary is never someone else's file: one that exists (another run's, or left by a
    // killed one) is refused, not replaced or removed.
    std::error_code ec;
    if (fs::exists(fs::symlink_status(tmp_, ec))) {
      throw InputError(path, "",
                       "its temporary " + tmp_ +
                           " exists (another export running, or left by a killed one); remove "
                           "it to write here");
    }
  }
  ~WriterBase() override {
    if (!closed_) {
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }

 protected:
  // The node's key after the checks every layout needs.
  std::string check(const NodeFeatures& node) {
    NAVBRIDGE_CHECK(
        node.values.size() == static_cast<std::size_t>(sim::kPanoramaViews) * info_.size,
        "a node's features are not 36 x D floats");
    std::string key = node.scan + "_" + node.viewpoint;
    if (!keys_.insert(key).second) {
      throw InputError(path_, key,
                       "written twice: two worlds have scan " + node.scan + " (give each once)");
    }
    return key;
  }
  void commit() {
    fs::rename(tmp_, path_);
    closed_ = true;
  }

  std::string path_;
  std::string tmp_;
  FeatureFileInfo info_;
  std::set<std::string> keys_;
  bool closed_ = false;
};

class TsvWriter : public WriterBase {
 public:
  TsvWriter(const std::string& path, const FeatureFileInfo& info)
      : WriterBase(path, info), out_(tmp_, std::ios::binary | std::ios::trunc) {
    if (!out_) throw InputError(path, "", "cannot create " + tmp_);
    head_ = fmt::format("\t{}\t{}\t{}\t", info.image_w, info.image_h, formatVfov(info.vfov_deg));
  }
  void add(const NodeFeatures& node) override {
    check(node);
    const std::vector<std::uint8_t> bytes = float32LittleEndian(node.values);
    out_ << node.scan << '\t' << node.viewpoint << head_ << base64Encode(bytes.data(), bytes.size())
         << '\n';
  }
  void close() override {
    out_.close();
    if (!out_) throw InputError(path_, "", "writing " + tmp_ + " failed");
    commit();
  }

 private:
  std::ofstream out_;
  std::string head_;
};

#if NAVBRIDGE_WITH_HDF5
// An HDF5 identifier closed by its own close function at the end of its scope.
class H5Id {
 public:
  H5Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~H5Id() {
    if (id_ >= 0) close_(id_);
  }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// HDF5 prints its error stack on stderr by default; navbridge reports errors itself.
void quietHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

void writeAttribute(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const void* value,
                    const std::string& path) {
  const H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  const H5Id attr(H5Acreate2(obj, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr, mem_type, value) < 0) {
    throw InputError(path, name, "writing the HDF5 attribute failed");
  }
}

void writeString(hid_t obj, const char* name, const std::string& value, const std::string& path) {
  const H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const char* text = value.c_str();
  writeAttribute(obj, name, type, type, &text, path);
}

void writeInt(hid_t obj, const char* name, int value, const std::string& path) {
  writeAttribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT, &value, path);
}

void writeDouble(hid_t obj, const char* name, double value, const std::string& path) {
  writeAttribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, path);
}

std::string readString(hid_t obj, const char* name, const std::string& source) {
  if (H5Aexists(obj, name) <= 0) throw InputError(source, name, "attribute missing");
  const H5Id attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  const H5Id type(H5Aget_type(attr), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING) throw InputError(source, name, "expected a string");
  if (H5Tis_variable_str(type) > 0) {
    const H5Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5Tget_cset(type));
    char* text = nullptr;
    if (H5Aread(attr, mem, &text) < 0 || !text) throw InputError(source, name, "unreadable");
    std::string value(text);
    H5free_memory(text);
    return value;
  }
  std::string value(H5Tget_size(type), '\0');
  if (H5Aread(attr, type, value.data()) < 0) throw InputError(source, name, "unreadable");
  return value.substr(0, value.find('\0'));
}

template <typename T>
T readNumber(hid_t obj, const char* name, hid_t mem_type, const std::string& source) {
  if (H5Aexists(obj, name) <= 0) throw InputError(source, name, "attribute missing");
  const H5Id attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  T value{};
  if (H5Aread(attr, mem_type, &value) < 0) throw InputError(source, name, "expected a number");
  return value;
}

class Hdf5Writer : public WriterBase {
 public:
  Hdf5Writer(const std::string& path, const FeatureFileInfo& info) : WriterBase(path, info) {
    quietHdf5();
    file_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file_ < 0) throw InputError(path, "", "cannot create the HDF5 file " + tmp_);
    writeInt(file_, "navbridge_features", 1, path);
    writeString(file_, "extractor", info.extractor, path);
    writeString(file_, "at", info.at, path);
    writeInt(file_, "image_w", info.image_w, path);
    writeInt(file_, "image_h", info.image_h, path);
    writeDouble(file_, "vfov", info.vfov_deg, path);
  }
  void add(const NodeFeatures& node) override {
    const std::string key = check(node);
    if (key.find('/') != std::string::npos) {
      throw InputError(path_, key, "an HDF5 dataset name cannot hold '/'");
    }
    const hsize_t dims[2] = {static_cast<hsize_t>(sim::kPanoramaViews),
                             static_cast<hsize_t>(info_.size)};
    const H5Id space(H5Screate_simple(2, dims, nullptr), H5Sclose);
    // No modification times in the objects: the same features give the same file.
    const H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl, false);
    const H5Id set(
        H5Dcreate2(file_, key.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
        H5Dclose);
    if (!set.ok() ||
        H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, node.values.data()) < 0) {
      throw InputError(path_, key, "writing the HDF5 dataset failed");
    }
    writeString(set, "scanId", node.scan, path_);
    writeString(set, "viewpointId", node.viewpoint, path_);
    writeInt(set, "image_w", info_.image_w, path_);
    writeInt(set, "image_h", info_.image_h, path_);
    writeDouble(set, "vfov", info_.vfov_deg, path_);
  }
  ~Hdf5Writer() override {
    if (file_ >= 0) H5Fclose(file_);
  }
  void close() override {
    const herr_t status = H5Fclose(file_);
    file_ = -1;
    if (status < 0) throw InputError(path_, "", "closing " + tmp_ + " failed");
    commit();
  }

 private:
  hid_t file_ = -1;
};
#endif

}  // namespace

bool hdf5Supported() { return NAVBRIDGE_WITH_HDF5 != 0; }

#if NAVBRIDGE_WITH_HDF5
FeatureFile readFeaturesHdf5(const std::string& path) {
  quietHdf5();
  if (!fs::is_regular_file(path) || H5Fis_hdf5(path.c_str()) <= 0) {
    throw InputError(path, "", "not an HDF5 file");
  }
  const H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw InputError(path, "", "cannot open the HDF5 file");
  FeatureFile out;
  if (readNumber<int>(file, "navbridge_features", H5T_NATIVE_INT, path) != 1) {
    throw InputError(path, "navbridge_features", "expected layout version 1");
  }
  out.info.extractor = readString(file, "extractor", path);
  out.info.at = readString(file, "at", path);
  out.info.image_w = readNumber<int>(file, "image_w", H5T_NATIVE_INT, path);
  out.info.image_h = readNumber<int>(file, "image_h", H5T_NATIVE_INT, path);
  out.info.vfov_deg = readNumber<double>(file, "vfov", H5T_NATIVE_DOUBLE, path);
  std::vector<std::string> names;
  H5Literate(
      file, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  for (const std::string& key : names) {
    const H5Id set(H5Dopen2(file, key.c_str(), H5P_DEFAULT), H5Dclose);
    if (!set.ok()) throw InputError(path, key, "not a dataset");
    const H5Id type(H5Dget_type(set), H5Tclose);
    const H5Id space(H5Dget_space(set), H5Sclose);
    hsize_t dims[2] = {0, 0};
    if (H5Tget_class(type) != H5T_FLOAT || H5Tget_size(type) != 4 ||
        H5Sget_simple_extent_ndims(space) != 2 ||
        H5Sget_simple_extent_dims(space, dims, nullptr) != 2 ||
        dims[0] != static_cast<hsize_t>(sim::kPanoramaViews) || dims[1] == 0) {
      throw InputError(path, key, "expected a (36, D) float32 dataset");
    }
    if (out.info.size == 0) out.info.size = static_cast<int>(dims[1]);
    if (dims[1] != static_cast<hsize_t>(out.info.size)) {
      throw InputError(
          path, key,
          fmt::format("D = {} differs from the first dataset's {}", dims[1], out.info.size));
    }
    NodeFeatures node;
    node.scan = readString(set, "scanId", path + ": " + key);
    node.viewpoint = readString(set, "viewpointId", path + ": " + key);
    if (node.scan + "_" + node.viewpoint != key) {
      throw InputError(path, key, "its scanId and viewpointId name another node");
    }
    node.values.resize(static_cast<std::size_t>(dims[0] * dims[1]));
    if (H5Dread(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, node.values.data()) < 0) {
      throw InputError(path, key, "reading the dataset failed");
    }
    out.nodes.push_back(std::move(node));
  }
  return out;
}
#else
FeatureFile readFeaturesHdf5(const std::string& path) {
  throw InputError(path, "",
                   "this navbridge was built without HDF5 (apt-get install libhdf5-dev and "
                   "reconfigure)");
}
#endif

const char* featureFormatName(FeatureFormat format) {
  return format == FeatureFormat::kHdf5 ? "hdf5" : "tsv";
}

FeatureFormat parseFeatureFormat(const std::string& text, const std::string& source) {
  if (text == "tsv") return FeatureFormat::kTsv;
  if (text == "hdf5") return FeatureFormat::kHdf5;
  throw InputError(source, "", "expected tsv or hdf5, got '" + text + "'");
}

std::unique_ptr<FeatureWriter> makeFeatureWriter(FeatureFormat format, const std::string& path,
                                                 const FeatureFileInfo& info) {
  NAVBRIDGE_CHECK(info.size > 0, "a feature file needs D > 0");
  if (format == FeatureFormat::kHdf5) {
#if NAVBRIDGE_WITH_HDF5
    return std::make_unique<Hdf5Writer>(path, info);
#else
    throw InputError(path, "--format",
                     "hdf5: this navbridge was built without HDF5 (apt-get install libhdf5-dev "
                     "and reconfigure); --format tsv works");
#endif
  }
  return std::make_unique<TsvWriter>(path, info);
}

FeatureFile readFeaturesTsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open");
  FeatureFile file;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    file.nodes.push_back(parseTsvLine(line, fmt::format("{}:{}", path, line_no), file.info));
  }
  if (file.nodes.empty()) throw InputError(path, "", "no feature lines");
  return file;
}

bool isFeatureFile(FeatureFormat format, const std::string& path) {
  if (format == FeatureFormat::kHdf5) {
    if (!hdf5Supported()) return false;
    try {
      readFeaturesHdf5(path);
      return true;
    } catch (const InputError&) {
      return false;
    }
  }
  // A TSV file may be gigabytes: its first line decides.
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!in || !std::getline(in, line)) return false;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  try {
    FeatureFileInfo info;
    parseTsvLine(line, path, info);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

std::shared_ptr<const FeatureLookup> loadFeatureLookup(const std::string& path,
                                                       const std::string& option,
                                                       FeatureFileInfo* info_out) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(option + " " + path, "",
                     "no such file (a feature file of navbridge features)");
  }
  const bool hdf5 = isFeatureFile(FeatureFormat::kHdf5, path);
  FeatureFile file = hdf5 ? readFeaturesHdf5(path) : readFeaturesTsv(path);
  if (file.nodes.empty() || file.info.size <= 0) {
    throw InputError(option + " " + path, "", "holds no node's features");
  }
  auto lookup = std::make_shared<FeatureLookup>(path, file.info.size);
  for (auto& n : file.nodes) lookup->add(n.scan, n.viewpoint, std::move(n.values));
  if (info_out) *info_out = file.info;
  return lookup;
}

}  // namespace navbridge::bridge
