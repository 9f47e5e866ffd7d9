// The viewer's static files: a request target mapped to a file under the static folder.
#pragma once

#include <filesystem>
#include <optional>
#include <string_view>

namespace posetree::web {

// The file `target` names under `root` ("/" is index.html), or none when the target leaves the
// folder (.., encoded characters) or names no regular file.
std::optional<std::filesystem::path> resolve_static(const std::filesystem::path& root,
                                                    std::string_view target);

// The Content-Type for a file's extension.
const char* mime_type(const std::filesystem::path& file);

}  // namespace posetree::web
