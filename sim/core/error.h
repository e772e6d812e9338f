#pragma once

// Errors for bad user input (files, configs, command-line options).
//
// navbridge separates three kinds of failure (see STYLE.md):
//  1. programmer mistakes: NAVBRIDGE_CHECK aborts with a message;
//  2. bad user input: InputError, naming the file and the field path or line;
//  3. expected outcomes (no plan, blocked, off-graph): status values, never exceptions.

#include <stdexcept>
#include <string>

namespace navbridge {

/// Bad input from a file or option. what() reads "<source>: <field>: <message>", for example
/// "17DRP5sb8fy_connectivity.json: [12].unobstructed: expected 38 booleans, got 37".
class InputError : public std::runtime_error {
 public:
  /// `source` is the file (or option) the input came from, `field` the path inside it (may be
  /// empty), `message` what was wrong and what was expected.
  InputError(std::string source, std::string field, std::string message);

  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  std::string source_;
  std::string field_;
  std::string message_;
};

/// Aborts the process with file, line and message. For programmer mistakes only.
[[noreturn]] void checkFailed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace navbridge

#define NAVBRIDGE_CHECK(cond, msg)                                         \
  do {                                                                     \
    if (!(cond)) ::navbridge::checkFailed(#cond, __FILE__, __LINE__, msg); \
  } while (false)
