// Atomic writes under faults: a full disk (ENOSPC, by the writer's test hook) keeps the previous
// file and leaves no temporary; temporaries are hidden, and those of killed writers are removed.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <catch2/catch.hpp>

#include "posetree/core/atomic_file.h"
#include "test_support.h"

namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Sets POSETREE_FAULT_ENOSPC_AFTER for one scope.
struct DiskFullAfter {
  explicit DiskFullAfter(long long bytes) {
    ::setenv("POSETREE_FAULT_ENOSPC_AFTER", std::to_string(bytes).c_str(), 1);
  }
  ~DiskFullAfter() { ::unsetenv("POSETREE_FAULT_ENOSPC_AFTER"); }
};

}  // namespace

TEST_CASE("a full disk fails the write by name, keeps the previous file and leaves no temporary") {
  const std::string dir = posetree::test::make_temp_dir("atomic-enospc");
  const std::string path = dir + "/lib.ptree";
  REQUIRE(posetree::write_file_atomically(path, "old contents"));
  {
    DiskFullAfter full(5);
    const posetree::Status s = posetree::write_file_atomically(path, std::string(4096, 'n'));
    REQUIRE_FALSE(s);
    CHECK(s.error().message ==
          path + ": write failed: No space left on device (the previous file is unchanged)");
    // A pair: neither destination changes.
    const posetree::Status pair = posetree::write_files_atomically(
        {{dir + "/labels.npy", "labels"}, {path, std::string(100, 'x')}});
    REQUIRE_FALSE(pair);
    CHECK(pair.error().message.find("No space left on device") != std::string::npos);
  }
  CHECK(read_all(path) == "old contents");
  CHECK(names_in(dir) == std::vector<std::string>{"lib.ptree"});
  // The disk has room again: the write goes through.
  REQUIRE(posetree::write_file_atomically(path, "new contents"));
  CHECK(read_all(path) == "new contents");
}

TEST_CASE("temporaries are hidden, and those of writers that were killed are removed") {
  const std::string dir = posetree::test::make_temp_dir("atomic-stale");
  const std::string path = dir + "/lib.ptree";
  // What a writer killed mid-write leaves (a pid that cannot be alive), and one of a live process.
  std::ofstream(dir + "/.lib.ptree.tmp.999999999") << "partial";
  std::ofstream(dir + "/.lib.ptree.old.999999999") << "backup";
  const std::string live = dir + "/.lib.ptree.tmp." + std::to_string(::getppid());
  std::ofstream(live) << "someone else's";
  REQUIRE(posetree::write_file_atomically(path, "contents"));
  CHECK(names_in(dir) ==
        std::vector<std::string>{".lib.ptree.tmp." + std::to_string(::getppid()), "lib.ptree"});
}
