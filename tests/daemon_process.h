// Starts posetreed as a child process for tests, and stops it.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace posetree::test {

class DaemonProcess {
 public:
  // Starts `posetreed --index INDEX --bind tcp://127.0.0.1:* ARGS...` (ARGS may name another
  // --bind) and waits until it serves.
  DaemonProcess(const std::string& index_path, const std::string& log_path, int threads = 2,
                const std::vector<std::string>& args = {});
  ~DaemonProcess();
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  bool running() const { return !endpoint_.empty(); }
  const std::string& endpoint() const { return endpoint_; }
  void signal(int signo) const;
  // Sends SIGTERM and returns the exit status (-1 when it did not exit within 10 s).
  int stop();
  // The exit status of a daemon that exited before serving (-1 while it serves or ran fine).
  int early_exit_status() const { return early_exit_; }

 private:
  pid_t pid_ = -1;
  std::string endpoint_;
  int early_exit_ = -1;
};

}  // namespace posetree::test
