#include "posetree/core/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace posetree {

static std::string errno_text() {
  return std::strerror(errno);
}

static std::string parent_dir(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

static std::string base_name(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A hidden name beside `path` for this process ("DIR/.NAME.tmp.PID"): a glob for the file, a
// folder listing or a daemon's path never sees it.
static std::string side_name(const std::string& path, const char* tag) {
  return parent_dir(path) + "/." + base_name(path) + tag + std::to_string(::getpid());
}

// Removes what killed writers of `path` left behind: side names whose process is gone.
static void remove_stale_side_files(const std::string& path) {
  const std::string dir = parent_dir(path);
  DIR* listing = ::opendir(dir.c_str());
  if (listing == nullptr) return;
  const std::string stem = "." + base_name(path);
  while (const dirent* entry = ::readdir(listing)) {
    const std::string name = entry->d_name;
    if (name.compare(0, stem.size(), stem) != 0) continue;
    const std::string rest = name.substr(stem.size());
    for (const char* tag : {".tmp.", ".old."}) {
      const std::size_t n = std::strlen(tag);
      if (rest.compare(0, n, tag) != 0) continue;
      char* end = nullptr;
      const long pid = std::strtol(rest.c_str() + n, &end, 10);
      if (pid <= 0 || *end != '\0' || pid == ::getpid()) continue;
      if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)
        ::unlink((dir + "/" + name).c_str());
    }
  }
  ::closedir(listing);
}

// Test hook: POSETREE_FAULT_ENOSPC_AFTER=N makes the write of every temporary fail with ENOSPC
// once N of its bytes are written, as a full disk does (tests of the failure paths).
static long long fault_after_bytes() {
  const char* text = std::getenv("POSETREE_FAULT_ENOSPC_AFTER");
  return text != nullptr ? std::atoll(text) : -1;
}

static ssize_t checked_write(int fd, const char* data, std::size_t size, std::size_t written,
                             long long fault_after) {
  if (fault_after >= 0) {
    if (static_cast<long long>(written) >= fault_after) {
      errno = ENOSPC;
      return -1;
    }
    size = std::min<std::size_t>(size, static_cast<std::size_t>(fault_after) - written);
  }
  return ::write(fd, data, size);
}

// Writes `bytes` to a new temporary beside `path` and fsyncs it; returns the temporary's name.
static Result<std::string> write_temporary(const std::string& path, std::string_view bytes) {
  remove_stale_side_files(path);
  const std::string temp = side_name(path, ".tmp.");
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{path + ": cannot create temporary file " + temp + ": " + errno_text()};
  const long long fault_after = fault_after_bytes();
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n =
        checked_write(fd, bytes.data() + done, bytes.size() - done, done, fault_after);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = errno_text();
      ::close(fd);
      ::unlink(temp.c_str());
      return Error{path + ": write failed: " + why + " (the previous file is unchanged)"};
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = errno_text();
    ::unlink(temp.c_str());
    return Error{path + ": fsync/close failed: " + why};
  }
  return temp;
}

// The rename itself is durable only once the directory entry is flushed.
static void sync_parent(const std::string& path) {
  const int dir = ::open(parent_dir(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

Status write_file_atomically(const std::string& path, std::string_view bytes) {
  Result<std::string> temp = write_temporary(path, bytes);
  if (!temp) return temp.error();
  if (::rename(temp.value().c_str(), path.c_str()) != 0) {
    const std::string why = errno_text();
    ::unlink(temp.value().c_str());
    return Error{path + ": rename failed: " + why};
  }
  sync_parent(path);
  return Ok{};
}

Status write_files_atomically(const std::vector<std::pair<std::string, std::string_view>>& files) {
  std::vector<std::string> temps;
  std::vector<std::string> backups;  // per file: a hard link to the old file, or "" if none
  const auto remove_all = [](const std::vector<std::string>& paths) {
    for (const std::string& p : paths) {
      if (!p.empty()) ::unlink(p.c_str());
    }
  };
  for (std::size_t f = 0; f < files.size(); ++f) {
    for (std::size_t g = 0; g < f; ++g) {
      if (files[f].first == files[g].first) {
        return Error{files[f].first + ": given twice as an output of one write"};
      }
    }
  }
  // 1. Every new file whole and on disk before any destination changes.
  for (const auto& [path, bytes] : files) {
    Result<std::string> temp = write_temporary(path, bytes);
    if (!temp) {
      remove_all(temps);
      return temp.error();
    }
    temps.push_back(temp.value());
  }
  // 2. Per destination in order: a hard link to the file it replaces (the way back), then the
  // rename. On a failure, the destinations already replaced are put back.
  for (std::size_t f = 0; f < files.size(); ++f) {
    const std::string& path = files[f].first;
    const std::string backup = side_name(path, ".old.");
    ::unlink(backup.c_str());
    std::string why;
    if (::link(path.c_str(), backup.c_str()) == 0) {
      backups.push_back(backup);
    } else if (errno == ENOENT) {
      backups.emplace_back();
    } else {
      why = "cannot keep the previous file while replacing it: " + errno_text();
    }
    if (why.empty() && ::rename(temps[f].c_str(), path.c_str()) == 0) continue;
    if (why.empty()) why = "rename failed: " + errno_text();
    for (std::size_t g = 0; g < f; ++g) {
      const std::string& dest = files[g].first;
      if (backups[g].empty()) {
        ::unlink(dest.c_str());
      } else if (::rename(backups[g].c_str(), dest.c_str()) == 0) {
        backups[g].clear();
      }
    }
    remove_all({temps.begin() + static_cast<std::ptrdiff_t>(f), temps.end()});
    remove_all(backups);
    for (const auto& file : files) sync_parent(file.first);
    return Error{path + ": " + why + (f > 0 ? " (the files already replaced were put back)" : "")};
  }
  remove_all(backups);
  for (const auto& file : files) sync_parent(file.first);
  return Ok{};
}

Result<std::string> read_binary_file(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Error{path + ": cannot open file: " + errno_text()};
  const std::streamoff size = in.tellg();
  if (size < 0) return Error{path + ": cannot read file size"};
  if (static_cast<std::size_t>(size) > max_bytes) {
    return Error{path + ": file is " + std::to_string(size) + " bytes, more than the limit of " +
                 std::to_string(max_bytes)};
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size)) return Error{path + ": read failed"};
  return bytes;
}

}  // namespace posetree
