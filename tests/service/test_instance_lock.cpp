// One instance per unit identity: a second lock on the same rsu_id is refused with the owner's
// PID, in this process and from another; another rsu_id is fine; the lock goes with its owner.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/error.h"
#include "service/instance_lock.h"

namespace p2cws::service {
namespace {

std::string Dir(const std::string& name) {
  std::string d = ::testing::TempDir() + "/lock-" + name;
  std::filesystem::remove_all(d);
  return d;
}

TEST(InstanceLock, SecondHolderIsRefusedWithThePid) {
  const std::string dir = Dir("a");
  auto first = InstanceLock::Acquire(dir, "rsu-1");
  try {
    InstanceLock::Acquire(dir, "rsu-1");
    FAIL() << "a second lock was granted";
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("PID " + std::to_string(getpid())), std::string::npos) << m;
    EXPECT_NE(m.find("rsu-1.lock"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(InstanceLock::Acquire(dir, "rsu-2"));  // another identity
  // Another process is refused while we hold it...
  pid_t child = fork();
  if (child == 0) {
    try {
      InstanceLock::Acquire(dir, "rsu-1");
      _exit(0);
    } catch (const core::Error&) {
      _exit(3);
    }
  }
  int st = 0;
  waitpid(child, &st, 0);
  EXPECT_EQ(WEXITSTATUS(st), 3);
  // ... and granted once we let go.
  first.reset();
  child = fork();
  if (child == 0) {
    try {
      InstanceLock::Acquire(dir, "rsu-1");
      _exit(0);
    } catch (const core::Error&) {
      _exit(3);
    }
  }
  waitpid(child, &st, 0);
  EXPECT_EQ(WEXITSTATUS(st), 0);
}

TEST(InstanceLock, UncreatableDirectoryIsNamed) {
  try {
    InstanceLock::Acquire("/proc/no-such-dir/x", "rsu-1");
    FAIL() << "a lock in /proc";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/no-such-dir/x"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace p2cws::service
