#include "bridge/graph/nav_graph.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <queue>
#include <sstream>
#include <thread>
#include <utility>

#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {
namespace {

constexpr double kMaxCoordinateM = 1e5;  // |position coordinate| of a viewpoint

namespace fs = std::filesystem;

// Line and column (1-based) of byte offset `pos` in `text`.
std::string lineColumn(const std::string& text, std::size_t pos) {
  std::size_t line = 1;
  std::size_t col = 1;
  pos = std::min(pos, text.size());
  for (std::size_t i = 0; i < pos; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

// Streaming (SAX) reader of a connectivity file: no DOM is built, and every error names the
// record and field it occurred in.
class ConnectivityReader : public nlohmann::json_sax<Json> {
 public:
  ConnectivityReader(const std::string& text, const std::string& source)
      : text_(text), source_(source) {}

  std::vector<ViewpointRecord> take() { return std::move(records_); }

  bool null() override { return scalar("null"); }
  bool boolean(bool v) override {
    if (depth_ == 3 && (field_ == Field::kVisible || field_ == Field::kUnobstructed)) {
      (field_ == Field::kVisible ? current_.visible : current_.unobstructed).push_back(v);
      ++array_len_;
      return true;
    }
    if (depth_ == 2 && field_ == Field::kIncluded) {
      current_.included = v;
      return true;
    }
    return scalar("a boolean");
  }
  bool number_integer(number_integer_t v) override { return number(static_cast<double>(v)); }
  bool number_unsigned(number_unsigned_t v) override { return number(static_cast<double>(v)); }
  bool number_float(number_float_t v, const string_t&) override { return number(v); }
  bool string(string_t& v) override {
    if (depth_ == 2 && field_ == Field::kImageId) {
      current_.image_id = std::move(v);
      return true;
    }
    return scalar("a string");
  }
  bool binary(binary_t&) override { return scalar("binary data"); }

  bool start_object(std::size_t) override {
    if (depth_ == 1) {
      current_ = ViewpointRecord{};
      seen_ = 0;
      depth_ = 2;
      return true;
    }
    return scalar("an object");
  }
  bool key(string_t& k) override {
    static const std::pair<const char*, Field> kFields[] = {
        {"image_id", Field::kImageId},          {"pose", Field::kPose},
        {"included", Field::kIncluded},         {"visible", Field::kVisible},
        {"unobstructed", Field::kUnobstructed}, {"height", Field::kHeight}};
    for (const auto& [name, f] : kFields) {
      if (k == name) {
        field_ = f;
        const unsigned bit = 1u << static_cast<unsigned>(f);
        if (seen_ & bit) fail(recordPath() + "." + k, "duplicate field");
        seen_ |= bit;
        return true;
      }
    }
    fail(recordPath() + "." + k,
         "unknown field (expected image_id, pose, included, visible, unobstructed, height)");
  }
  bool end_object() override {
    static const char* kNames[] = {"image_id", "pose",         "included",
                                   "visible",  "unobstructed", "height"};
    for (unsigned f = 0; f < 6; ++f) {
      if (!(seen_ & (1u << f))) fail(recordPath() + "." + kNames[f], "missing field");
    }
    records_.push_back(std::move(current_));
    depth_ = 1;
    field_ = Field::kNone;
    return true;
  }
  bool start_array(std::size_t) override {
    if (depth_ == 0) {
      depth_ = 1;
      return true;
    }
    if (depth_ == 2 &&
        (field_ == Field::kPose || field_ == Field::kVisible || field_ == Field::kUnobstructed)) {
      depth_ = 3;
      array_len_ = 0;
      return true;
    }
    return scalar("an array");
  }
  bool end_array() override {
    if (depth_ == 3) {
      if (field_ == Field::kPose && array_len_ != 16) {
        fail(fieldPath(), fmt::format("expected 16 numbers, got {}", array_len_));
      }
      depth_ = 2;
      return true;
    }
    if (depth_ == 1) {
      depth_ = 0;
      return true;
    }
    return true;
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    throw InputError(source_, lineColumn(text_, position == 0 ? 0 : position - 1),
                     "malformed JSON: " + jsonErrorMessage(ex.what(), true));
  }

 private:
  enum class Field : unsigned {
    kImageId,
    kPose,
    kIncluded,
    kVisible,
    kUnobstructed,
    kHeight,
    kNone
  };

  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    throw InputError(source_, path, message);
  }
  std::string recordPath() const { return "[" + std::to_string(records_.size()) + "]"; }
  std::string fieldPath() const {
    static const char* kNames[] = {"image_id", "pose",         "included",
                                   "visible",  "unobstructed", "height"};
    return recordPath() + "." + kNames[static_cast<unsigned>(field_)];
  }
  bool number(double v) {
    if (depth_ == 3 && field_ == Field::kPose) {
      if (array_len_ < 16) current_.pose[array_len_] = v;
      ++array_len_;
      return true;
    }
    if (depth_ == 2 && field_ == Field::kHeight) {
      current_.height = v;
      return true;
    }
    return scalar("a number");
  }
  // Reports a value of the wrong kind at the current place.
  [[noreturn]] bool scalar(const char* what) {
    if (depth_ == 0)
      fail("(top level)", std::string("expected an array of viewpoint records, got ") + what);
    if (depth_ == 1) fail(recordPath(), std::string("expected a viewpoint object, got ") + what);
    static const char* kExpected[] = {"a string",
                                      "an array of 16 numbers",
                                      "a boolean",
                                      "an array of booleans",
                                      "an array of booleans",
                                      "a number"};
    if (depth_ == 3) {
      const char* elem = field_ == Field::kPose ? "a number" : "a boolean";
      fail(fmt::format("{}[{}]", fieldPath(), array_len_),
           std::string("expected ") + elem + ", got " + what);
    }
    fail(fieldPath(),
         std::string("expected ") + kExpected[static_cast<unsigned>(field_)] + ", got " + what);
  }

  const std::string& text_;
  const std::string& source_;
  std::vector<ViewpointRecord> records_;
  ViewpointRecord current_;
  unsigned seen_ = 0;
  int depth_ = 0;  // 0 top, 1 in records array, 2 in a record, 3 in a field's array
  Field field_ = Field::kNone;
  std::size_t array_len_ = 0;
};

std::string scanIdFromPath(const std::string& path) {
  std::string name = fs::path(path).filename().string();
  const std::string suffix = "_connectivity.json";
  if (name.size() > suffix.size() &&
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    return name.substr(0, name.size() - suffix.size());
  }
  return fs::path(path).stem().string();
}

// Shortest representation of a double that parses back to the same value ("1", "-0.934268").
void appendNumber(std::string& out, double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    fmt::format_to(std::back_inserter(out), "{}", static_cast<long long>(v));
  } else {
    fmt::format_to(std::back_inserter(out), "{}", v);
  }
}

void appendBools(std::string& out, const std::vector<bool>& v) {
  out += '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ',';
    out += v[i] ? "true" : "false";
  }
  out += ']';
}

}  // namespace

std::vector<ViewpointRecord> parseConnectivity(const std::string& text, const std::string& source) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(source, "", "empty file, expected an array of viewpoint records");
  }
  ConnectivityReader reader(text, source);
  Json::sax_parse(text, &reader);
  return reader.take();
}

NavGraph::NavGraph(std::string scan_id, std::vector<ViewpointRecord> records, std::string source)
    : scan_id_(std::move(scan_id)), source_(std::move(source)), records_(std::move(records)) {
  const std::size_t n = records_.size();
  if (n == 0) throw InputError(source_, "", "no viewpoint records");
  positions_.resize(n);
  positions_f_.resize(n);
  index_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const ViewpointRecord& r = records_[i];
    const std::string at = "[" + std::to_string(i) + "]";
    if (r.image_id.empty()) throw InputError(source_, at + ".image_id", "empty viewpoint id");
    for (std::size_t k = 0; k < 16; ++k) {
      if (!std::isfinite(r.pose[k])) {
        throw InputError(source_, fmt::format("{}.pose[{}]", at, k), "not a finite number");
      }
    }
    if (r.pose[12] != 0.0 || r.pose[13] != 0.0 || r.pose[14] != 0.0 || r.pose[15] != 1.0) {
      throw InputError(source_, at + ".pose", "last row of the 4x4 matrix must be 0 0 0 1");
    }
    if (!std::isfinite(r.height)) throw InputError(source_, at + ".height", "not a finite number");
    // Positions beyond 100 km are not a building: they overflow grids and maps built on them.
    for (const std::size_t k : {std::size_t{3}, std::size_t{7}, std::size_t{11}}) {
      if (std::abs(r.pose[k]) > kMaxCoordinateM) {
        throw InputError(source_, fmt::format("{}.pose[{}]", at, k),
                         fmt::format("a position coordinate of {} m, expected |x| <= {} m",
                                     r.pose[k], kMaxCoordinateM));
      }
    }
    if (std::abs(r.height) > kMaxCoordinateM) {
      throw InputError(source_, at + ".height",
                       fmt::format("{} m, expected |height| <= {} m", r.height, kMaxCoordinateM));
    }
    if (r.visible.size() != n) {
      throw InputError(source_, at + ".visible",
                       fmt::format("expected {} booleans, got {}", n, r.visible.size()));
    }
    if (r.unobstructed.size() != n) {
      throw InputError(source_, at + ".unobstructed",
                       fmt::format("expected {} booleans, got {}", n, r.unobstructed.size()));
    }
    auto [it, inserted] = index_.emplace(r.image_id, static_cast<int>(i));
    if (!inserted) {
      throw InputError(
          source_, at + ".image_id",
          fmt::format("duplicate viewpoint id {} (also [{}])", r.image_id, it->second));
    }
    positions_[i] = Eigen::Vector3d(r.pose[3], r.pose[7], r.pose[11]);
    positions_f_[i] = Eigen::Vector3f(static_cast<float>(r.pose[3]), static_cast<float>(r.pose[7]),
                                      static_cast<float>(r.pose[11]));
    if (r.included) ++included_count_;
  }
  adj_offsets_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    adj_offsets_[i] = static_cast<int>(adj_.size());
    if (!records_[i].included) continue;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || !records_[i].unobstructed[j] || !records_[j].included) continue;
      if (!records_[j].unobstructed[i]) {
        throw InputError(source_, fmt::format("[{}].unobstructed[{}]", i, j),
                         fmt::format("true, but [{}].unobstructed[{}] is false (the graph must be "
                                     "undirected)",
                                     j, i));
      }
      adj_.push_back(static_cast<int>(j));
      if (j > i) ++edge_count_;
    }
  }
  adj_offsets_[n] = static_cast<int>(adj_.size());
}

std::optional<int> NavGraph::find(std::string_view viewpoint_id) const {
  auto it = index_.find(std::string(viewpoint_id));
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

Eigen::Vector3d NavGraph::floorPoint(int ix) const {
  return position(ix) - Eigen::Vector3d(0.0, 0.0, record(ix).height);
}

IndexRange NavGraph::neighbours(int ix) const {
  const auto i = static_cast<std::size_t>(ix);
  return {adj_.data() + adj_offsets_[i], adj_.data() + adj_offsets_[i + 1]};
}

bool NavGraph::adjacent(int a, int b) const {
  for (int j : neighbours(a)) {
    if (j == b) return true;
  }
  return false;
}

double NavGraph::headingBetween(int from, int to) const {
  const Eigen::Vector3d d = position(to) - position(from);
  return headingOf(d.x(), d.y());
}

double NavGraph::elevationBetween(int from, int to) const {
  const Eigen::Vector3d d = position(to) - position(from);
  if (d.x() == 0.0 && d.y() == 0.0 && d.z() == 0.0) return 0.0;
  return elevationOf(d.x(), d.y(), d.z());
}

const NavGraph::ShortestPaths& NavGraph::paths() const {
  std::call_once(paths_once_, [this] {
    const int n = size();
    auto sp = std::make_unique<ShortestPaths>();
    sp->dist.assign(static_cast<std::size_t>(n) * n, kInfDistance);
    sp->pred.assign(static_cast<std::size_t>(n) * n, -1);
    using Item = std::pair<double, int>;
    std::vector<Item> heap;
    for (int s = 0; s < n; ++s) {
      double* dist = sp->dist.data() + static_cast<std::size_t>(s) * n;
      int* pred = sp->pred.data() + static_cast<std::size_t>(s) * n;
      dist[s] = 0.0;
      pred[s] = s;
      heap.clear();
      heap.emplace_back(0.0, s);
      while (!heap.empty()) {
        std::pop_heap(heap.begin(), heap.end(), std::greater<>());
        const auto [d, u] = heap.back();
        heap.pop_back();
        if (d > dist[u]) continue;
        for (int v : neighbours(u)) {
          const double nd = d + straightDistance(u, v);
          if (nd < dist[v]) {
            dist[v] = nd;
            pred[v] = u;
            heap.emplace_back(nd, v);
            std::push_heap(heap.begin(), heap.end(), std::greater<>());
          }
        }
      }
    }
    paths_ = std::move(sp);
  });
  return *paths_;
}

double NavGraph::distance(int a, int b) const {
  if (a == b) return 0.0;
  return paths().dist[static_cast<std::size_t>(a) * static_cast<std::size_t>(size()) +
                      static_cast<std::size_t>(b)];
}

const double* NavGraph::distancesFrom(int a) const {
  return paths().dist.data() + static_cast<std::size_t>(a) * static_cast<std::size_t>(size());
}

std::vector<int> NavGraph::shortestPath(int a, int b) const {
  const ShortestPaths& sp = paths();
  const int* pred = sp.pred.data() + static_cast<std::size_t>(a) * static_cast<std::size_t>(size());
  if (pred[b] < 0) return {};
  std::vector<int> path{b};
  while (path.back() != a) path.push_back(pred[path.back()]);
  std::reverse(path.begin(), path.end());
  return path;
}

std::unique_ptr<NavGraph> loadConnectivityFile(const std::string& path) {
  const std::string source = fs::path(path).filename().string();
  std::string text;
  try {
    text = readFileText(path);
  } catch (const InputError&) {
    throw InputError(path, "", "cannot open connectivity file");
  }
  return std::make_unique<NavGraph>(scanIdFromPath(path), parseConnectivity(text, source), source);
}

std::string writeConnectivity(const std::vector<ViewpointRecord>& records) {
  std::string out;
  out.reserve(records.size() * (records.size() * 12 + 300));
  out += '[';
  for (std::size_t i = 0; i < records.size(); ++i) {
    const ViewpointRecord& r = records[i];
    if (i) out += ", ";
    out += "{\"image_id\":";
    out += Json(r.image_id).dump();
    out += ",\"pose\":[";
    for (std::size_t k = 0; k < 16; ++k) {
      if (k) out += ',';
      appendNumber(out, r.pose[k]);
    }
    out += "],\"included\":";
    out += r.included ? "true" : "false";
    out += ",\"visible\":";
    appendBools(out, r.visible);
    out += ",\"unobstructed\":";
    appendBools(out, r.unobstructed);
    out += ",\"height\":";
    appendNumber(out, r.height);
    out += '}';
  }
  out += ']';
  return out;
}

NavGraphSet NavGraphSet::load(const std::string& dir, const std::vector<std::string>& scans,
                              unsigned threads) {
  NavGraphSet set;
  set.dir_ = dir;
  if (!fs::is_directory(dir)) throw InputError(dir, "", "connectivity directory not found");
  std::vector<std::string> ids = scans;
  if (ids.empty()) {
    const fs::path list = fs::path(dir) / "scans.txt";
    if (fs::exists(list)) {
      std::istringstream in(readFileText(list.string()));
      std::string tok;
      while (in >> tok) ids.push_back(tok);
      if (ids.empty()) throw InputError(list.string(), "", "no scan ids listed");
    } else {
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (e.is_regular_file() && name.size() > 18 &&
            name.compare(name.size() - 18, 18, "_connectivity.json") == 0) {
          ids.push_back(name.substr(0, name.size() - 18));
        }
      }
      std::sort(ids.begin(), ids.end());
      if (ids.empty()) {
        throw InputError(dir, "", "no scans.txt and no *_connectivity.json files");
      }
    }
  }
  std::vector<std::unique_ptr<NavGraph>> graphs(ids.size());
  std::vector<std::exception_ptr> errors(ids.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < ids.size(); i = next++) {
      try {
        const fs::path file = fs::path(dir) / (ids[i] + "_connectivity.json");
        if (!fs::exists(file)) {
          throw InputError(file.string(), "",
                           "connectivity file for scan " + ids[i] + " not found");
        }
        graphs[i] = loadConnectivityFile(file.string());
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  unsigned n_threads = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  n_threads = static_cast<unsigned>(std::min<std::size_t>(n_threads, ids.size()));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < n_threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (errors[i]) std::rethrow_exception(errors[i]);
  }
  for (auto& g : graphs) set.add(std::move(g));
  return set;
}

void NavGraphSet::add(std::unique_ptr<NavGraph> graph) {
  const std::string id = graph->scanId();
  if (graphs_.count(id)) throw InputError(dir_, "", "scan " + id + " listed twice");
  order_.push_back(id);
  graphs_.emplace(id, std::move(graph));
}

const NavGraph* NavGraphSet::find(std::string_view scan_id) const {
  auto it = graphs_.find(std::string(scan_id));
  return it == graphs_.end() ? nullptr : it->second.get();
}

const NavGraph& NavGraphSet::scan(std::string_view scan_id) const {
  const NavGraph* g = find(scan_id);
  if (!g) {
    throw InputError(dir_.empty() ? std::string("navigation graphs") : dir_, "",
                     "unknown scan " + std::string(scan_id));
  }
  return *g;
}

}  // namespace navbridge::bridge
