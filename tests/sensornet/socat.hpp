// A socat pty pair for tests and benchmarks: the "port" that disappears and comes back.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace sensornet_test {
/// A socat pty pair with stable link names, restartable (the "port" that disappears).
class Socat {
 public:
  explicit Socat(std::string dir) : dir_(std::move(dir)) {
    std::filesystem::create_directories(dir_);
  }
  ~Socat() {
    kill();
    std::error_code ignored;  // the links socat made, and the folder if nothing else is in it
    std::filesystem::remove(a(), ignored);
    std::filesystem::remove(b(), ignored);
    std::filesystem::remove(dir_, ignored);
  }
  bool start() {
    std::filesystem::remove(a());
    std::filesystem::remove(b());
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string la = "pty,raw,echo=0,link=" + a(), lb = "pty,raw,echo=0,link=" + b();
      ::execlp("socat", "socat", la.c_str(), lb.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    for (int i = 0; i < 400; ++i) {
      if (std::filesystem::exists(a()) && std::filesystem::exists(b())) return true;
      ::usleep(5000);
    }
    return false;
  }
  void kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  std::string a() const { return dir_ + "/a"; }
  std::string b() const { return dir_ + "/b"; }

 private:
  std::string dir_;
  pid_t pid_ = -1;
};

inline bool have_socat() {
  return std::system("command -v socat >/dev/null 2>&1") == 0;
}
}  // namespace sensornet_test
