#include "daemon_process.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "test_support.h"

namespace posetree::test {

DaemonProcess::DaemonProcess(const std::string& index_path, const std::string& log_path,
                             int threads) {
  const std::string thread_count = std::to_string(threads);
  const std::string ready = make_temp_dir("daemon-ready") + "/endpoint";
  pid_ = fork();
  if (pid_ == 0) {
    FILE* log = std::fopen(log_path.c_str(), "w");
    if (log) {
      dup2(fileno(log), 1);
      dup2(fileno(log), 2);
    }
    execl(POSETREED_PATH, POSETREED_PATH, "--index", index_path.c_str(), "--bind",
          "tcp://127.0.0.1:*", "--ready-file", ready.c_str(), "--threads", thread_count.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 200 && pid_ > 0; ++i) {
    std::ifstream in(ready);
    if (in >> endpoint_) return;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;  // exited before serving
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

DaemonProcess::~DaemonProcess() {
  if (pid_ > 0) stop();
}

void DaemonProcess::signal(int signo) const {
  if (pid_ > 0) kill(pid_, signo);
}

int DaemonProcess::stop() {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  for (int i = 0; i < 200; ++i) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
  return -1;
}

}  // namespace posetree::test
