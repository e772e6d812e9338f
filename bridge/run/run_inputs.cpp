#include "bridge/run/run_inputs.h"

#include <filesystem>
#include <fstream>

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

std::string splitOfFile(const std::string& episode_file) {
  std::string name = fs::path(episode_file).filename().string();
  const auto strip = [&name](const std::string& ext) {
    if (name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0) {
      name.resize(name.size() - ext.size());
      return true;
    }
    return false;
  };
  strip(".gz");
  if (!strip(".jsonl")) strip(".json");
  return name;
}

void recordRunInputs(const std::string& summary_path, const std::vector<std::string>& worlds,
                     const std::map<std::string, std::string>& robot_files) {
  Json s = parseJson(readFileText(summary_path), summary_path);
  Json w = Json::array();
  for (const auto& dir : worlds) w.push_back(fs::absolute(dir).lexically_normal().string());
  s["worlds"] = std::move(w);
  if (robot_files.size() == 1 && robot_files.begin()->first.empty()) {
    s["robot_file"] = fs::absolute(robot_files.begin()->second).lexically_normal().string();
  } else if (!robot_files.empty()) {
    Json r = Json::object();
    for (const auto& [name, file] : robot_files)
      r[name] = fs::absolute(file).lexically_normal().string();
    s["robot_files"] = std::move(r);
  }
  std::ofstream f(summary_path, std::ios::binary | std::ios::trunc);
  f << s.dump(2) << "\n";
  f.close();
  if (!f) throw InputError(summary_path, "", "cannot write the file");
}

}  // namespace navbridge::bridge
