// A test's clip imported, or the test stopped there naming the file and why (header-only: only
// the tests that link posetree_import include it).
#pragma once

#include <string>
#include <utility>

#include <catch2/catch.hpp>

#include "posetree/import/motion_importer.h"

namespace posetree::test {

inline ImportedClip imported(const std::string& path, const ImportOptions& options) {
  Result<ImportedClip> clip = import_clip(path, options);
  INFO(path << (clip.ok() ? "" : ": " + clip.error().message));
  REQUIRE(clip.ok());
  return std::move(clip.value());
}

}  // namespace posetree::test
