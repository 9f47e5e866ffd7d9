#include "daemon_process.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "test_support.h"

namespace posetree::test {

DaemonProcess::DaemonProcess(const std::string& index_path, const std::string& log_path,
                             int threads, const std::vector<std::string>& args) {
  const std::string ready = make_temp_dir("daemon-ready") + "/endpoint";
  std::vector<std::string> argv = {POSETREED_PATH,         "--index", index_path,
                                   "--ready-file",         ready,     "--threads",
                                   std::to_string(threads)};
  if (std::find(args.begin(), args.end(), "--bind") == args.end())
    argv.insert(argv.end(), {"--bind", "tcp://127.0.0.1:*"});
  argv.insert(argv.end(), args.begin(), args.end());
  launch(POSETREED_PATH, std::move(argv), log_path, ready);
}

DaemonProcess::DaemonProcess(const std::string& program, const std::vector<std::string>& args,
                             const std::string& log_path, int wait_ms) {
  const std::string ready = make_temp_dir("daemon-ready") + "/endpoint";
  std::vector<std::string> argv = {program};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--ready-file", ready});
  launch(program, std::move(argv), log_path, ready, wait_ms);
}

void DaemonProcess::launch(const std::string& program, std::vector<std::string> argv,
                           const std::string& log_path, const std::string& ready, int wait_ms) {
  std::vector<char*> pointers;
  for (std::string& a : argv) pointers.push_back(a.data());
  pointers.push_back(nullptr);
  pid_ = fork();
  if (pid_ == 0) {
    FILE* log = std::fopen(log_path.c_str(), "w");
    if (log) {
      dup2(fileno(log), 1);
      dup2(fileno(log), 2);
    }
    execv(program.c_str(), pointers.data());
    _exit(127);
  }
  for (int i = 0; i < wait_ms / 50 && pid_ > 0; ++i) {
    std::ifstream in(ready);
    if (in >> endpoint_) {
      in >> second_endpoint_;
      return;
    }
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;  // exited before serving
      early_exit_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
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

void DaemonProcess::kill_now() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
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
