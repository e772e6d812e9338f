#include "sim/core/json_input.h"

#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/core/error.h"

namespace navbridge {
namespace {

bool endsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string readGzip(const std::string& path, std::size_t max_bytes) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) throw InputError(path, "", "cannot open file");
  std::string out;
  char buf[1 << 16];
  int n = 0;
  while ((n = gzread(f, buf, sizeof(buf))) > 0) {
    if (out.size() + static_cast<std::size_t>(n) > max_bytes) {
      gzclose(f);
      throw InputError(path, "",
                       "decompresses to more than " + std::to_string(max_bytes) +
                           " bytes (the limit for a .gz input)");
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  int err = 0;
  const char* msg = gzerror(f, &err);
  std::string what = (n < 0 || err < 0) ? std::string(msg) : std::string();
  gzclose(f);
  if (!what.empty()) throw InputError(path, "", "cannot decompress: " + what);
  return out;
}

// The length of the well-formed UTF-8 sequence at text[i], or 0 if there is none (RFC 3629).
std::size_t utf8SequenceLength(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  std::size_t len = 0;
  unsigned char lo = 0x80;
  unsigned char hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    len = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;  // overlong
    if (c == 0xED) hi = 0x9F;  // surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;  // overlong
    if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + len > text.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < len; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return len;
}

}  // namespace

bool validUtf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t len = utf8SequenceLength(text, i);
    if (len == 0) return false;
    i += len;
  }
  return true;
}

std::string escapeInvalidUtf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t len = utf8SequenceLength(text, i);
    if (len == 0) {
      static const char kHex[] = "0123456789ABCDEF";
      const auto c = static_cast<unsigned char>(text[i]);
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
      ++i;
    } else {
      out.append(text.substr(i, len));
      i += len;
    }
  }
  return out;
}

void requireUtf8(std::string_view text, const std::string& source, const std::string& field) {
  if (validUtf8(text)) return;
  throw InputError(
      source, field,
      "invalid UTF-8 in \"" + escapeInvalidUtf8(text) + "\" (names, ids and paths must be UTF-8)");
}

std::string readFileText(const std::string& path) {
  return readFileText(path, kMaxDecompressedBytes);
}

std::string readFileText(const std::string& path, std::size_t max_decompressed_bytes) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(path, "", "is a directory, expected a file");
  }
  if (endsWith(path, ".gz")) return readGzip(path, max_decompressed_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, "", "read error");
  return ss.str();
}

std::string jsonErrorMessage(const std::string& what, bool parse_error) {
  std::string out = what;
  if (parse_error) {
    const auto pos = out.find(": ");
    if (pos != std::string::npos) out = out.substr(pos + 2);
  }
  for (auto tag = out.find("[json.exception."); tag != std::string::npos;
       tag = out.find("[json.exception.", tag)) {
    const auto end = out.find("] ", tag);
    if (end == std::string::npos) break;
    out.erase(tag, end + 2 - tag);
  }
  return escapeInvalidUtf8(out);
}

Json parseJson(const std::string& text, const std::string& source) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(source, "", "empty file, expected a JSON document");
  }
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    std::size_t line = 1;
    std::size_t col = 1;
    const std::size_t end = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    for (std::size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw InputError(source, "line " + std::to_string(line) + ", column " + std::to_string(col),
                     "malformed JSON: " + jsonErrorMessage(e.what(), true));
  } catch (const Json::exception& e) {
    // Other parser errors (a number too large for a double) carry no position.
    throw InputError(source, "", "malformed JSON: " + jsonErrorMessage(e.what(), false));
  }
}

void forEachNonBlankLine(std::string_view text,
                         const std::function<void(std::string_view line, int line_no)>& fn) {
  std::size_t start = 0;
  int line_no = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    ++line_no;
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    fn(line, line_no);
  }
}

std::vector<Json> parseJsonLines(const std::string& text, const std::string& source) {
  std::vector<Json> docs;
  forEachNonBlankLine(text, [&](std::string_view line, int line_no) {
    try {
      docs.push_back(Json::parse(line));
    } catch (const Json::parse_error& e) {
      throw InputError(source, "line " + std::to_string(line_no),
                       "malformed JSON: " + jsonErrorMessage(e.what(), true));
    } catch (const Json::exception& e) {
      throw InputError(source, "line " + std::to_string(line_no),
                       "malformed JSON: " + jsonErrorMessage(e.what(), false));
    }
  });
  if (docs.empty()) throw InputError(source, "", "empty file, expected JSON lines");
  return docs;
}

std::string jsonTypeName(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

bool JsonCursor::has(std::string_view key) const {
  return value_->is_object() && value_->find(key) != value_->end();
}

void JsonCursor::fail(const std::string& message) const {
  throw InputError(*source_, path_.empty() ? std::string("(top level)") : path_, message);
}

void JsonCursor::expectObject() const {
  if (!value_->is_object()) fail("expected an object, got " + jsonTypeName(*value_));
}

void JsonCursor::expectArray() const {
  if (!value_->is_array()) fail("expected an array, got " + jsonTypeName(*value_));
}

JsonCursor JsonCursor::operator[](std::string_view key) const {
  expectObject();
  auto it = value_->find(key);
  std::string child = path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  if (it == value_->end()) {
    throw InputError(*source_, child, "missing field");
  }
  return JsonCursor(*it, *source_, std::move(child));
}

JsonCursor JsonCursor::operator[](std::size_t i) const {
  expectArray();
  if (i >= value_->size()) {
    fail("index " + std::to_string(i) + " out of range for " + std::to_string(value_->size()) +
         " elements");
  }
  return JsonCursor((*value_)[i], *source_, path_ + "[" + std::to_string(i) + "]");
}

std::size_t JsonCursor::arraySize() const {
  expectArray();
  return value_->size();
}

std::string JsonCursor::asString() const {
  if (!value_->is_string()) fail("expected a string, got " + jsonTypeName(*value_));
  return value_->get<std::string>();
}

double JsonCursor::asDouble() const {
  if (!value_->is_number()) fail("expected a number, got " + jsonTypeName(*value_));
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

std::int64_t JsonCursor::asInt() const {
  if (value_->is_number_integer()) return value_->get<std::int64_t>();
  if (value_->is_number_float()) {
    const double v = value_->get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9.0e15) {
      return static_cast<std::int64_t>(v);
    }
    fail("expected an integer, got " + value_->dump());
  }
  fail("expected an integer, got " + jsonTypeName(*value_));
}

bool JsonCursor::asBool() const {
  if (!value_->is_boolean()) fail("expected a boolean, got " + jsonTypeName(*value_));
  return value_->get<bool>();
}

}  // namespace navbridge
