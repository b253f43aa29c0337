// One `p2cws serve` per unit identity: an exclusive lock (flock) on STATE_DIR/RSU_ID.lock that
// holds the owner's PID. A second instance with the same config would share the HTTP port, the
// MQTT client id (the broker disconnecting one for the other) and the status topic; it refuses to
// start instead, naming the other PID. The kernel drops the lock when the process ends (also on
// SIGKILL), so a stale file never blocks a restart.
#pragma once

#include <memory>
#include <string>

namespace p2cws::service {

class InstanceLock {
 public:
  // Creates `dir` if needed. Throws core::Error "another p2cws serve (PID n) runs as RSU_ID:
  // LOCKFILE is locked" when held, or naming the file when it cannot be created.
  static std::unique_ptr<InstanceLock> Acquire(const std::string& dir, const std::string& rsu_id);
  ~InstanceLock();
  InstanceLock(const InstanceLock&) = delete;
  InstanceLock& operator=(const InstanceLock&) = delete;
  const std::string& Path() const { return path_; }

 private:
  InstanceLock() = default;
  std::string path_;
  int fd_ = -1;
};

}  // namespace p2cws::service
