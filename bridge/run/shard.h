#pragma once

// Deterministic shards of a run by episode id, for job arrays (`--shard i/K`) and MPI ranks:
// every process given the same episodes and K agrees on which episodes are its own, whatever
// their order.

#include <string>

namespace navbridge::bridge {

struct Shard {
  int index = 0;  ///< 0 <= index < count.
  int count = 1;
};

/// "i/K" with 0 <= i < K; throws InputError naming `source` otherwise.
Shard parseShard(const std::string& text, const std::string& source = "--shard");
/// Whether the episode (or other key) `id` belongs to `shard`: a fixed hash of the id mod K.
bool inShard(const std::string& id, const Shard& shard);

}  // namespace navbridge::bridge
