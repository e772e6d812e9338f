#include "sim/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace navbridge {
namespace {

std::string compose(const std::string& source, const std::string& field,
                    const std::string& message) {
  std::string out = source;
  if (!field.empty()) out += ": " + field;
  out += ": " + message;
  return out;
}

}  // namespace

InputError::InputError(std::string source, std::string field, std::string message)
    : std::runtime_error(compose(source, field, message)),
      source_(std::move(source)),
      field_(std::move(field)),
      message_(std::move(message)) {}

void checkFailed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "navbridge: internal check failed at %s:%d: %s: %s\n", file, line, expr,
               msg.c_str());
  std::abort();
}

}  // namespace navbridge
