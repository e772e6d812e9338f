#include "sim/core/base64.h"

#include <cstring>

namespace navbridge {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

}  // namespace

std::string base64Encode(const std::uint8_t* data, std::size_t size) {
  std::string out;
  appendBase64(data, size, out);
  return out;
}

void appendBase64(const std::uint8_t* data, std::size_t size, std::string& out) {
  const std::size_t at = out.size();
  out.resize(at + (size + 2) / 3 * 4);
  char* o = out.data() + at;
  std::size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    const std::uint32_t v =
        (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) | data[i + 2];
    *o++ = kAlphabet[(v >> 18) & 63];
    *o++ = kAlphabet[(v >> 12) & 63];
    *o++ = kAlphabet[(v >> 6) & 63];
    *o++ = kAlphabet[v & 63];
  }
  if (i < size) {
    std::uint32_t v = std::uint32_t{data[i]} << 16;
    if (i + 1 < size) v |= std::uint32_t{data[i + 1]} << 8;
    *o++ = kAlphabet[(v >> 18) & 63];
    *o++ = kAlphabet[(v >> 12) & 63];
    *o++ = i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    *o++ = '=';
  }
}

std::optional<std::vector<std::uint8_t>> base64Decode(std::string_view text) {
  if (text.size() % 4 != 0) return std::nullopt;
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int pad = last ? (text[i + 3] == '=') + (text[i + 2] == '=') : 0;
    if (pad == 1 && text[i + 2] == '=') return std::nullopt;  // "x=y=" is not padding
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) {
      const int d = k >= 4 - pad ? 0 : base64Value(text[i + static_cast<std::size_t>(k)]);
      if (d < 0) return std::nullopt;
      v = (v << 6) | static_cast<std::uint32_t>(d);
    }
    out.push_back(static_cast<std::uint8_t>(v >> 16));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>(v >> 8));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(v));
  }
  return out;
}

std::vector<std::uint8_t> float32LittleEndian(const std::vector<float>& values) {
  static_assert(sizeof(float) == 4, "float32");
  std::vector<std::uint8_t> out(values.size() * 4);
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint32_t u = 0;
    std::memcpy(&u, &values[i], 4);
    for (int b = 0; b < 4; ++b) out[4 * i + b] = static_cast<std::uint8_t>(u >> (8 * b));
  }
  return out;
}

std::optional<std::vector<float>> floatsFromLittleEndian(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() % 4 != 0) return std::nullopt;
  std::vector<float> out(bytes.size() / 4);
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::uint32_t u = 0;
    for (int b = 0; b < 4; ++b) u |= std::uint32_t{bytes[4 * i + b]} << (8 * b);
    std::memcpy(&out[i], &u, 4);
  }
  return out;
}

void Float32Base64Writer::add(const float* values, std::size_t count) {
  static_assert(sizeof(float) == 4, "float32");
  // Every three bytes held make four characters: room for all of them at once, then written
  // through a pointer.
  const std::size_t chars = (static_cast<std::size_t>(held_) + 4 * count) / 3 * 4;
  const std::size_t at = out_.size();
  out_.resize(at + chars);
  char* o = out_.data() + at;
  std::uint32_t acc = acc_;
  int held = held_;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t u = 0;
    std::memcpy(&u, &values[i], 4);
    for (int b = 0; b < 4; ++b) {
      acc = (acc << 8) | ((u >> (8 * b)) & 0xFFu);
      if (++held == 3) {
        *o++ = kAlphabet[(acc >> 18) & 63];
        *o++ = kAlphabet[(acc >> 12) & 63];
        *o++ = kAlphabet[(acc >> 6) & 63];
        *o++ = kAlphabet[acc & 63];
        acc = 0;
        held = 0;
      }
    }
  }
  acc_ = acc;
  held_ = held;
}

void Float32Base64Writer::finish() {
  if (held_ == 0) return;
  const std::uint32_t acc = acc_ << (8 * (3 - held_));  // 1 or 2 bytes: "xx==" or "xxx="
  out_ += kAlphabet[(acc >> 18) & 63];
  out_ += kAlphabet[(acc >> 12) & 63];
  out_ += held_ == 2 ? kAlphabet[(acc >> 6) & 63] : '=';
  out_ += '=';
  acc_ = 0;
  held_ = 0;
}

std::string float32Base64(const float* values, std::size_t count) {
  std::string out;
  Float32Base64Writer w(out);
  w.add(values, count);
  w.finish();
  return out;
}

std::optional<std::vector<float>> float32FromBase64(std::string_view text) {
  const auto bytes = base64Decode(text);
  if (!bytes) return std::nullopt;
  return floatsFromLittleEndian(*bytes);
}

}  // namespace navbridge
