#pragma once

// Strict, path-aware reading of JSON input files.
//
// Every accessor either returns a value of the requested type or throws InputError naming the
// source file and the JSON path of the offending field ("[3].trajectory[2][1]: expected a
// number, got a string"). Numbers must be finite.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace navbridge {

using Json = nlohmann::json;

/// The most bytes a ".gz" file may decompress to (1 GiB): a small file of repeated bytes cannot
/// exhaust memory.
constexpr std::size_t kMaxDecompressedBytes = std::size_t{1} << 30;

/// Reads a whole file into memory ("-" is not special). Throws InputError if it cannot be read.
/// Files ending in ".gz" are decompressed; one that decompresses to more than
/// `max_decompressed_bytes` is refused with an InputError.
std::string readFileText(const std::string& path);
std::string readFileText(const std::string& path, std::size_t max_decompressed_bytes);

/// True when `text` is well-formed UTF-8 (no stray continuation bytes, truncated sequences,
/// overlong forms, surrogates or code points above U+10FFFF). JSON output needs it.
bool validUtf8(std::string_view text);

/// `text` with every byte that is not part of well-formed UTF-8 written as "\xNN", so that it
/// can go into a message or a JSON record. Well-formed text is returned unchanged.
std::string escapeInvalidUtf8(std::string_view text);

/// A JSON library message for users: without nlohmann's "[json.exception.NAME.ID] " tags and,
/// for a parse error (`parse_error`), its "parse error at line L, column C: " lead (callers
/// give the position themselves), with invalid UTF-8 escaped (the message quotes what it read).
std::string jsonErrorMessage(const std::string& what, bool parse_error);

/// Throws InputError(source, field, "invalid UTF-8 ...") unless `text` is well-formed UTF-8.
void requireUtf8(std::string_view text, const std::string& source, const std::string& field);

/// Parses `text` as one JSON document. Throws InputError with line and column on a syntax
/// error, and for empty input. `source` names the input in messages.
Json parseJson(const std::string& text, const std::string& source);

/// Calls `fn(line, line_no)` for every line of `text` that is not blank (spaces, tabs, "\r"),
/// numbering lines from 1; the last line may lack its newline. The one JSON-lines loop: records,
/// trajectories, RxR files and run folders are all read through it. `line` is valid during the
/// call only.
void forEachNonBlankLine(std::string_view text,
                         const std::function<void(std::string_view line, int line_no)>& fn);

/// Parses JSON Lines: one document per non-blank line. Errors name the line ("line 17").
std::vector<Json> parseJsonLines(const std::string& text, const std::string& source);

/// A read-only view of one JSON value, with its source file and path, for error messages.
class JsonCursor {
 public:
  JsonCursor(const Json& value, const std::string& source, std::string path = "")
      : value_(&value), source_(&source), path_(std::move(path)) {}

  const Json& json() const { return *value_; }
  const std::string& path() const { return path_; }
  const std::string& source() const { return *source_; }

  bool isObject() const { return value_->is_object(); }
  bool isArray() const { return value_->is_array(); }
  bool has(std::string_view key) const;

  /// The member `key` of an object; throws if this is not an object or the key is missing.
  JsonCursor operator[](std::string_view key) const;
  /// Element i of an array; throws if out of range.
  JsonCursor operator[](std::size_t i) const;
  /// Number of elements; throws if this is not an array.
  std::size_t arraySize() const;
  /// Throws unless this is an object (resp. array).
  void expectObject() const;
  void expectArray() const;

  std::string asString() const;
  double asDouble() const;     ///< any finite JSON number
  std::int64_t asInt() const;  ///< an integer (a float with an integral value is accepted)
  bool asBool() const;

  /// Throws InputError for this value's path with `message`.
  [[noreturn]] void fail(const std::string& message) const;

 private:
  const Json* value_;
  const std::string* source_;
  std::string path_;
};

/// The JSON type name used in messages ("a string", "an array", ...).
std::string jsonTypeName(const Json& value);

}  // namespace navbridge
