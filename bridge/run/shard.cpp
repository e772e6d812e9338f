#include "bridge/run/shard.h"

#include <cstdint>
#include <cstdlib>

#include "sim/core/error.h"

namespace navbridge::bridge {

Shard parseShard(const std::string& text, const std::string& source) {
  const auto slash = text.find('/');
  Shard s;
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    char* end = nullptr;
    const std::string a = text.substr(0, slash);
    const std::string b = text.substr(slash + 1);
    const long i = std::strtol(a.c_str(), &end, 10);
    ok = *end == '\0';
    const long k = std::strtol(b.c_str(), &end, 10);
    ok = ok && *end == '\0' && k >= 1 && k <= 1000000 && i >= 0 && i < k;
    s.index = static_cast<int>(i);
    s.count = static_cast<int>(k);
  }
  if (!ok) {
    throw InputError(source, "", "expected i/K with 0 <= i < K (e.g. 0/4), got '" + text + "'");
  }
  return s;
}

bool inShard(const std::string& id, const Shard& shard) {
  if (shard.count <= 1) return true;
  // FNV-1a, then a final mix so that similar ids spread evenly.
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : id) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  return static_cast<int>(h % static_cast<std::uint64_t>(shard.count)) == shard.index;
}

}  // namespace navbridge::bridge
