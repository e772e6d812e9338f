#include "bridge/run/run_folder.h"

#include <filesystem>
#include <fstream>

#include "bridge/episode/record.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

std::set<std::string> recoverRun(const std::string& path) {
  std::set<std::string> done;
  if (!fs::exists(path)) return done;
  const std::string text = readFileText(path);
  std::string kept;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) break;  // no newline: cut short
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    try {
      done.insert(recordFromJson(line, path).instr_id);
      kept += line + "\n";
    } catch (const std::exception&) {
      break;
    }
  }
  if (kept.size() != text.size()) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << kept;
  }
  return done;
}

void readRecordLines(const std::string& path, std::map<std::string, std::string>& lines) {
  const std::string text = readFileText(path);
  std::size_t start = 0;
  int line_no = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.empty()) continue;
    // The id alone: summarizeLines reads every record whole (and names a bad one).
    std::string id;
    try {
      id = Json::parse(line).at("instr_id").get<std::string>();
    } catch (const std::exception& e) {
      throw InputError(path, "line " + std::to_string(line_no),
                       std::string("not an episode record: ") + e.what());
    }
    auto [it, added] = lines.emplace(id, line);
    if (!added && it->second != line) {
      throw InputError(path, "line " + std::to_string(line_no),
                       "episode " + id + " is already in the run with a different record");
    }
  }
}

void writeSortedRecords(const std::string& path, const std::map<std::string, std::string>& lines) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(tmp, "", "cannot open for writing");
    for (const auto& [id, line] : lines) out << line << '\n';
    out.flush();
    if (!out) throw InputError(tmp, "", "write failed");
  }
  fs::rename(tmp, path);
}

}  // namespace navbridge::bridge
