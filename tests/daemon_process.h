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
  // Starts `PROGRAM ARGS... --ready-file F` (posetree-broker, a posetreed replica) and waits until
  // F is written (at most `wait_ms`); its whitespace-separated words are the endpoints.
  DaemonProcess(const std::string& program, const std::vector<std::string>& args,
                const std::string& log_path, int wait_ms = 10000);
  ~DaemonProcess();
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  bool running() const { return !endpoint_.empty(); }
  const std::string& endpoint() const { return endpoint_; }
  // The ready file's second word (the broker's back end); empty when there is none.
  const std::string& second_endpoint() const { return second_endpoint_; }
  void signal(int signo) const;
  // SIGKILL, and waits for it to be gone.
  void kill_now();
  // Sends SIGTERM and returns the exit status (-1 when it did not exit within 10 s).
  int stop();
  // The exit status of a daemon that exited before serving (-1 while it serves or ran fine).
  int early_exit_status() const { return early_exit_; }

 private:
  void launch(const std::string& program, std::vector<std::string> argv,
              const std::string& log_path, const std::string& ready, int wait_ms = 10000);

  pid_t pid_ = -1;
  std::string endpoint_;
  std::string second_endpoint_;
  int early_exit_ = -1;
};

}  // namespace posetree::test
