// The service tests' indexes: contents made in the test, written to a file and loaded as
// posetreed serves them.
#pragma once

#include <memory>
#include <string>

#include "posetree/daemon/served_index.h"
#include "posetree/format/index_contents.h"

namespace posetree::test {

// Fills what KNN tests do not look at around `contents`' clips and codes: zero poses, four
// exemplars (the first frames of four equal stretches) under a four-leaf tree whose nodes 0..3
// are leaves, metadata "{}".
void add_four_exemplars(IndexContents& contents);

// Writes `contents` to a temporary file named `name` and loads it (REQUIREs that both work).
std::shared_ptr<const daemon::ServedIndex> serve_contents(const IndexContents& contents,
                                                          const std::string& name);

}  // namespace posetree::test
