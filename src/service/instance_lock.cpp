#include "service/instance_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "core/error.h"

namespace p2cws::service {

std::unique_ptr<InstanceLock> InstanceLock::Acquire(const std::string& dir,
                                                    const std::string& rsu_id) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw core::Error("state_dir '" + dir + "': cannot create: " + ec.message());
  std::unique_ptr<InstanceLock> lock(new InstanceLock());
  lock->path_ = dir + "/" + rsu_id + ".lock";
  lock->fd_ = ::open(lock->path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock->fd_ < 0)
    throw core::Error(lock->path_ + ": cannot open the instance lock: " + std::strerror(errno));
  if (::flock(lock->fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {};
    const ssize_t n = ::pread(lock->fd_, buf, sizeof buf - 1, 0);
    std::string pid = n > 0 ? std::string(buf, static_cast<size_t>(n)) : "?";
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    throw core::Error("another p2cws serve (PID " + pid + ") runs as rsu_id '" + rsu_id +
                      "': " + lock->path_ +
                      " is locked (stop it, or give this one another "
                      "rsu_id)");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(lock->fd_, 0) != 0 ||
      ::pwrite(lock->fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size()))
    throw core::Error(lock->path_ + ": cannot write the PID: " + std::strerror(errno));
  return lock;
}

InstanceLock::~InstanceLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace p2cws::service
