#pragma once

// Base64 (RFC 4648: standard alphabet '+' '/', '=' padding) and float32 arrays as the
// little-endian bytes that feature files (bridge/features/feature_file.h) and the agent protocol
// (docs/agent-protocol.md) carry. Pure functions, thread-safe.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace navbridge {

/// Standard base64 of `size` bytes, padded.
std::string base64Encode(const std::uint8_t* data, std::size_t size);
/// The same appended to `out`, in its storage (a reused `out` allocates nothing once large
/// enough).
void appendBase64(const std::uint8_t* data, std::size_t size, std::string& out);
/// The bytes of `text`, or nullopt when it is not padded standard base64.
std::optional<std::vector<std::uint8_t>> base64Decode(std::string_view text);

/// `values` as little-endian float32 bytes, and back (nullopt unless a multiple of 4 bytes).
std::vector<std::uint8_t> float32LittleEndian(const std::vector<float>& values);
std::optional<std::vector<float>> floatsFromLittleEndian(const std::vector<std::uint8_t>& bytes);

/// base64Encode of the little-endian float32 bytes of `values[0, count)`, without building the
/// byte buffer.
std::string float32Base64(const float* values, std::size_t count);

/// Appends to `out` the base64 of float32 values given in pieces, as one padded text (the
/// pieces back to back): add() each piece, then finish(). Writes into `out`'s storage, so a
/// caller that reuses `out` allocates nothing once it is large enough.
class Float32Base64Writer {
 public:
  explicit Float32Base64Writer(std::string& out) : out_(out) {}
  void add(const float* values, std::size_t count);
  /// Writes the last 1 or 2 bytes held, with padding. Nothing may be added afterwards.
  void finish();

 private:
  std::string& out_;
  std::uint32_t acc_ = 0;  // the bytes held (fewer than 3), most significant first
  int held_ = 0;
};
/// The floats of float32Base64 text, or nullopt when it is not padded base64 of a multiple of
/// 4 bytes.
std::optional<std::vector<float>> float32FromBase64(std::string_view text);

}  // namespace navbridge
