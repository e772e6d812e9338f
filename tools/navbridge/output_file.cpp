#include "tools/navbridge/output_file.h"

#include <array>
#include <filesystem>
#include <fstream>

#include "sim/core/error.h"

namespace navbridge::tools {

namespace fs = std::filesystem;

void checkReplaceable(const std::string& path, const std::string& option,
                      const std::string& kind_name,
                      const std::function<bool(const std::string& path)>& is_kind) {
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(path, ec);
  if (ec || !fs::exists(link)) return;
  if (fs::is_symlink(link)) {
    throw InputError(path, option,
                     "is a symbolic link; navbridge does not write through it (remove it or "
                     "choose another " +
                         option + ")");
  }
  if (!fs::is_regular_file(link)) {
    throw InputError(path, option, "exists and is not a regular file");
  }
  bool ok = false;
  try {
    ok = is_kind(path);
  } catch (const InputError&) {
    ok = false;
  }
  if (!ok) {
    throw InputError(path, option,
                     "exists and is not " + kind_name +
                         "; navbridge replaces only a file of the kind it writes (remove it or "
                         "choose another " +
                         option + ")");
  }
}

bool isPngFile(const std::string& path) {
  static constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P',  'N',  'G',
                                                              '\r', '\n', 0x1a, '\n'};
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> head{};
  if (!in.read(head.data(), head.size())) return false;
  for (std::size_t i = 0; i < head.size(); ++i) {
    if (static_cast<unsigned char>(head[i]) != kSignature[i]) return false;
  }
  return true;
}

}  // namespace navbridge::tools
