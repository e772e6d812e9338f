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
/// The bytes of `text`, or nullopt when it is not padded standard base64.
std::optional<std::vector<std::uint8_t>> base64Decode(std::string_view text);

/// `values` as little-endian float32 bytes, and back (nullopt unless a multiple of 4 bytes).
std::vector<std::uint8_t> float32LittleEndian(const std::vector<float>& values);
std::optional<std::vector<float>> floatsFromLittleEndian(const std::vector<std::uint8_t>& bytes);

/// base64Encode of the little-endian float32 bytes of `values[0, count)`, without building the
/// byte buffer.
std::string float32Base64(const float* values, std::size_t count);
/// The floats of float32Base64 text, or nullopt when it is not padded base64 of a multiple of
/// 4 bytes.
std::optional<std::vector<float>> float32FromBase64(std::string_view text);

}  // namespace navbridge
