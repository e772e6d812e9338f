#pragma once

// Output files a command replaces: only a file of the kind the command writes (its own output of
// an earlier run), never anything else a user keeps under that name.

#include <functional>
#include <string>

namespace navbridge::tools {

/// Refuses to write `path` (InputError naming the path and `option`, exit 2) when it exists and
/// is not a regular file, or when `is_kind` says its contents are not `kind_name` (e.g. "a PNG
/// image", "an R2R episode file"). Nothing to check when it does not exist. A symlink is refused:
/// writing through it would replace a file the link's target names.
void checkReplaceable(const std::string& path, const std::string& option,
                      const std::string& kind_name,
                      const std::function<bool(const std::string& path)>& is_kind);

/// Whether `path` starts with the PNG signature.
bool isPngFile(const std::string& path);

}  // namespace navbridge::tools
