// The site editor's save path (service/site_edit.h, service/atomic_file.h): a full disk, a
// failing fsync / close, a device that drops bytes, a failed rename — the site file is never
// replaced by anything but the verified new bytes, success is reported only then, and FILE.bak
// stays a good copy. Failures come from a fault-injecting FileOps (always runs), from the
// kernel's file-size limit (RLIMIT_FSIZE: a real short write, unprivileged, always runs) and
// from a full tmpfs (root only; skipped with a message otherwise). Also: nesting bounds, the
// caller's site check, and messages that never name the site's directory.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "service/atomic_file.h"
#include "service/site_edit.h"
#include "service/site_json.h"
#include "site/site.h"

namespace p2cws::service {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// A fresh folder per test.
std::string TestDir(const std::string& name) {
  // The process id keeps concurrent runs (other checkouts on this machine) apart.
  std::string d = ::testing::TempDir() + "/site-edit-" + std::to_string(getpid()) + "-" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A valid site with `regions` regions (each ~125 bytes of YAML): 37 make a ~4.9 KB file.
json SiteJson(int regions, int width = 768, int height = 576) {
  json s = {{"image_size_px", {width, height}},
            {"crosswalks", {{{"id", "cw1"}, {"entrance_px", {{310, 330}, {420, 325}}}}}}};
  s["regions"] = json::array();
  for (int i = 0; i < regions; ++i) {
    const int v = 10 + 10 * (i % 50);
    s["regions"].push_back({{"label", "region-" + std::to_string(i)},
                            {"ade20k", 9},
                            {"polygon_px", {{10, v}, {200, v}, {200, v + 8}, {10, v + 8}}}});
  }
  return s;
}

// Writes a valid site file through the editor itself, returns its bytes.
std::string MakeSite(const std::string& path, int regions) {
  std::ofstream(path) << "name: edit-test\n";
  const SiteSaveResult r = SaveSiteJson(path, SiteJson(regions), false);
  EXPECT_TRUE(r.ok) << r.error;
  fs::remove(path + ".bak");
  return Slurp(path);
}

// Runs `fn` on a thread with a 1 MiB stack (the default is 8 MiB): code that recurses once
// per level of its input dies here on deep input instead of merely being slow.
void RunOnSmallStack(const std::function<void()>& fn) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, 1024 * 1024);
  pthread_t t;
  auto call = [](void* f) -> void* {
    (*static_cast<const std::function<void()>*>(f))();
    return nullptr;
  };
  ASSERT_EQ(pthread_create(&t, &attr, call, const_cast<std::function<void()>*>(&fn)), 0);
  pthread_join(t, nullptr);
  pthread_attr_destroy(&attr);
}

// FileOps that fail on demand.
class FaultyOps : public FileOps {
 public:
  std::string only_suffix;     // faults apply to paths ending so ("" : all)
  long fail_after_bytes = -1;  // write(): ENOSPC once this many bytes are written
  bool drop_bytes = false;     // write(): report success, write only half (a lying device)
  int fail_fsync_call = 0;     // the n-th fsync (1-based) fails with EIO
  bool fail_close = false;     // close() of a faulted file fails with EIO
  bool fail_rename = false;
  int fsyncs = 0;
  std::vector<std::string> renamed;

  int Open(const std::string& path, int flags, mode_t mode) override {
    const int fd = FileOps::Open(path, flags, mode);
    faulted_ = only_suffix.empty() || (path.size() >= only_suffix.size() &&
                                       path.compare(path.size() - only_suffix.size(),
                                                    only_suffix.size(), only_suffix) == 0);
    if (faulted_) fault_fd_ = fd;
    return fd;
  }
  ssize_t Write(int fd, const char* data, size_t size) override {
    if (fd != fault_fd_) return FileOps::Write(fd, data, size);
    if (drop_bytes) {
      (void)FileOps::Write(fd, data, size / 2);
      return static_cast<ssize_t>(size);
    }
    if (fail_after_bytes >= 0) {
      const long room = fail_after_bytes - written_;
      if (room <= 0) {
        errno = ENOSPC;
        return -1;
      }
      size = std::min(size, static_cast<size_t>(room));  // a short write, then ENOSPC
    }
    const ssize_t n = FileOps::Write(fd, data, size);
    if (n > 0) written_ += n;
    return n;
  }
  int Fsync(int fd) override {
    if (++fsyncs == fail_fsync_call) {
      errno = EIO;
      return -1;
    }
    return FileOps::Fsync(fd);
  }
  int Close(int fd) override {
    const int rc = FileOps::Close(fd);
    if (fd == fault_fd_ && fail_close) {
      fault_fd_ = -1;
      errno = EIO;
      return -1;
    }
    return rc;
  }
  int Rename(const std::string& from, const std::string& to) override {
    if (fail_rename) {
      errno = EXDEV;
      return -1;
    }
    renamed.push_back(to);
    return FileOps::Rename(from, to);
  }

 private:
  bool faulted_ = false;
  int fault_fd_ = -1;
  long written_ = 0;
};

struct Fixture {
  std::string dir, path, before, bak_before;
  explicit Fixture(const std::string& name) : dir(TestDir(name)), path(dir + "/site.yaml") {
    before = MakeSite(path, 50);
    bak_before = "# an older good site\n" + before;
    std::ofstream(path + ".bak") << bak_before;
  }
  // Nothing changed on disk, no temporary left behind.
  void ExpectUntouched(const SiteSaveResult& r, const std::string& what) const {
    EXPECT_FALSE(r.ok) << what;
    EXPECT_FALSE(r.error.empty()) << what;
    EXPECT_EQ(Slurp(path), before) << what << ": the site file changed";
    EXPECT_EQ(Slurp(path + ".bak"), bak_before) << what << ": the backup changed";
    EXPECT_FALSE(fs::exists(path + ".tmp")) << what;
    EXPECT_FALSE(fs::exists(path + ".bak.tmp")) << what;
    EXPECT_EQ(r.error.find(dir), std::string::npos) << what << ": names the folder: " << r.error;
  }
};

TEST(SiteEdit, DiskFullWhileWritingTheSiteChangesNothing) {
  Fixture f("enospc");
  FaultyOps ops;
  ops.only_suffix = "site.yaml.tmp";
  ops.fail_after_bytes = 4096;
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), false, {}, &ops);
  f.ExpectUntouched(r, "ENOSPC after 4096 bytes");
  EXPECT_NE(r.error.find("No space left on device"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("site.yaml.tmp"), std::string::npos) << r.error;
}

TEST(SiteEdit, DiskFullWhileWritingTheBackupChangesNothing) {
  Fixture f("enospc-bak");
  FaultyOps ops;
  ops.only_suffix = "site.yaml.bak.tmp";
  ops.fail_after_bytes = 100;
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), false, {}, &ops);
  f.ExpectUntouched(r, "ENOSPC in the backup");
  EXPECT_NE(r.error.find("backup"), std::string::npos) << r.error;
}

TEST(SiteEdit, FailedFsyncCloseOrRenameChangesNothing) {
  {
    Fixture f("fsync");
    FaultyOps ops;
    ops.fail_fsync_call = 1;  // the staged site's fsync
    f.ExpectUntouched(SaveSiteJson(f.path, SiteJson(52), false, {}, &ops), "fsync EIO");
  }
  {
    Fixture f("close");
    FaultyOps ops;
    ops.only_suffix = "site.yaml.tmp";
    ops.fail_close = true;
    f.ExpectUntouched(SaveSiteJson(f.path, SiteJson(52), false, {}, &ops), "close EIO");
  }
  {
    Fixture f("rename");
    FaultyOps ops;
    ops.fail_rename = true;
    const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), false, {}, &ops);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(Slurp(f.path), f.before);
    EXPECT_FALSE(fs::exists(f.path + ".tmp"));
  }
}

TEST(SiteEdit, ADeviceThatDropsBytesIsCaughtByTheReadBack) {
  Fixture f("lying");
  FaultyOps ops;
  ops.only_suffix = "site.yaml.tmp";
  ops.drop_bytes = true;
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), false, {}, &ops);
  f.ExpectUntouched(r, "dropped bytes");
  EXPECT_NE(r.error.find("does not hold what was written"), std::string::npos) << r.error;
}

TEST(SiteEdit, FailedDirectorySyncIsNotReportedAsSuccess) {
  // Count the fsyncs of a successful save first (staged site, backup file and its directory,
  // the site's directory), then fail the last one: after the rename.
  FaultyOps count;
  Fixture g("dirsync-count");
  ASSERT_TRUE(SaveSiteJson(g.path, SiteJson(52), false, {}, &count).ok);
  Fixture f("dirsync");
  FaultyOps ops;
  ops.fail_fsync_call = count.fsyncs;
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), false, {}, &ops);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("cannot sync directory"), std::string::npos) << r.error;
}

TEST(SiteEdit, SuccessfulSaveIsDurableAndKeepsTheOldSiteAsBackup) {
  Fixture f("ok");
  FaultyOps ops;  // no faults: counts
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), false, {}, &ops);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(Slurp(f.path + ".bak"), f.before);
  const std::string after = Slurp(f.path);
  EXPECT_NE(after, f.before);
  EXPECT_NE(after.find("region-51"), std::string::npos);
  EXPECT_NO_THROW(site::LoadSite(f.path));
  EXPECT_GE(ops.fsyncs, 4) << "file and directory of both the backup and the site";
  EXPECT_EQ(ops.renamed, (std::vector<std::string>{f.path + ".bak", f.path}));
  EXPECT_FALSE(fs::exists(f.path + ".tmp"));
}

TEST(SiteEdit, AnInvalidSiteOnDiskNeverBecomesTheBackup) {
  Fixture f("bad-old");
  std::ofstream(f.path) << "name: broken\nimage_size_px: [768]\n";
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(3), false);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(Slurp(f.path + ".bak"), f.bak_before) << "the last good backup is kept";
}

TEST(SiteEdit, DryRunWritesNothing) {
  Fixture f("dry");
  const SiteSaveResult r = SaveSiteJson(f.path, SiteJson(52), true);
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(Slurp(f.path), f.before);
  EXPECT_EQ(Slurp(f.path + ".bak"), f.bak_before);
  EXPECT_FALSE(fs::exists(f.path + ".tmp"));
}

// The kernel's own short write: RLIMIT_FSIZE makes write() stop at the limit (EFBIG), as a full
// disk does. The limit is put exactly where the file could be cut into a shorter, still valid
// site (after a whole region): what an unchecked write on a full disk leaves behind.
TEST(SiteEdit, KernelShortWriteIsAFailureNotATruncatedSite) {
  const std::string dir = TestDir("fsize");
  const std::string path = dir + "/site.yaml";
  const std::string before = MakeSite(path, 37);
  ASSERT_GT(before.size(), 4096u);
  std::ofstream(path + ".bak") << before;
  // The bytes the editor writes for the edit (same emitter), and a cut after a whole region.
  const std::string scratch = dir + "/scratch.yaml";
  std::ofstream(scratch) << before;
  ASSERT_TRUE(SaveSiteJson(scratch, SiteJson(38), false).ok);
  const std::string full = Slurp(scratch);
  const size_t cut = full.rfind("\n  - ade20k:", 4096) + 1;
  ASSERT_GT(cut, 1000u);
  ASSERT_LT(cut, full.size());
  std::ofstream(scratch) << full.substr(0, cut);
  ASSERT_NO_THROW(site::LoadSite(scratch)) << "the cut file would look valid";

  struct sigaction ign {
  }, old{};
  ign.sa_handler = SIG_IGN;
  sigaction(SIGXFSZ, &ign, &old);
  rlimit saved{};
  getrlimit(RLIMIT_FSIZE, &saved);
  rlimit lim = saved;
  lim.rlim_cur = cut;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &lim), 0);
  const SiteSaveResult r = SaveSiteJson(path, SiteJson(38), false);
  setrlimit(RLIMIT_FSIZE, &saved);
  sigaction(SIGXFSZ, &old, nullptr);

  EXPECT_FALSE(r.ok) << "a short write reported as success";
  EXPECT_NE(r.error.find("File too large"), std::string::npos) << r.error;
  EXPECT_EQ(Slurp(path), before) << "the site file was replaced by a truncated one";
  EXPECT_EQ(Slurp(path + ".bak"), before) << "the backup was damaged";
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

// A real full filesystem: a 64 KiB tmpfs (needs root and mount(2); skipped otherwise).
TEST(SiteEdit, FullTmpfsIsAFailureNotATruncatedSite) {
  if (geteuid() != 0)
    GTEST_SKIP() << "needs root to mount a small tmpfs (the FileOps and "
                    "RLIMIT_FSIZE tests cover the same path unprivileged)";
  const std::string dir = TestDir("tmpfs");
  if (mount("p2cws-test", dir.c_str(), "tmpfs", 0, "size=64k") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  }
  struct Unmount {
    std::string d;
    ~Unmount() { umount2(d.c_str(), MNT_DETACH); }
  } unmount{dir};
  const std::string path = dir + "/site.yaml";
  const std::string before = MakeSite(path, 50);
  std::ofstream(path + ".bak") << before;
  // Fill the filesystem but for ~1 KB.
  {
    std::ofstream fill(dir + "/filler", std::ios::binary);
    const std::string block(1024, 'x');
    for (int i = 0; i < 80 && fill; ++i) fill << block << std::flush;
  }
  const SiteSaveResult r = SaveSiteJson(path, SiteJson(52), false);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("No space left on device"), std::string::npos) << r.error;
  EXPECT_EQ(Slurp(path), before);
  EXPECT_EQ(Slurp(path + ".bak"), before);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(SiteEdit, DeepNestingIsRefusedWithoutRecursion) {
  const std::string dir = TestDir("deep");
  const std::string path = dir + "/site.yaml";
  const std::string before = MakeSite(path, 1);
  // {"regions": [[[[...]]]]} 10 000 deep: the body that crashed the service.
  json deep = json::array();
  for (int i = 0; i < 10000; ++i) deep = json::array({std::move(deep)});
  // On a 1 MiB stack: an unbounded recursion over 10 000 levels overflows it (SIGSEGV).
  const json body = {{"regions", std::move(deep)}};  // built here: copying recurses too
  SiteSaveResult r;
  RunOnSmallStack([&] { r = SaveSiteJson(path, body, false); });
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("nested deeper than 63 levels"), std::string::npos) << r.error;
  EXPECT_EQ(Slurp(path), before);
  // At the bound: a value 63 deep converts; 64 does not.
  json at = json::array();
  for (int i = 1; i < 63; ++i) at = json::array({at});
  EXPECT_EQ(JsonDepth(at), 63);
  EXPECT_NO_THROW(JsonToYaml(at, 63));
  EXPECT_THROW(JsonToYaml(json::array({at}), 63), std::exception);
}

TEST(SiteJson, NestingDepthOfRawBodies) {
  EXPECT_EQ(JsonNestingDepth(""), 0);
  EXPECT_EQ(JsonNestingDepth("{}"), 1);
  EXPECT_EQ(JsonNestingDepth(R"({"a": [[1, 2], {"b": [3]}]})"), 4);
  EXPECT_EQ(JsonNestingDepth(R"({"s": "[[[[[[[[ \" {{{{"})"), 1) << "brackets in strings";
  EXPECT_EQ(JsonNestingDepth(R"(["\\", [[]]])"), 3) << "an escaped backslash ends no string";
  EXPECT_EQ(JsonNestingDepth(std::string(10000, '[')), kMaxSiteJsonDepth + 1) << "stops early";
  EXPECT_EQ(JsonNestingDepth("]]]][[", 64), 2) << "stray closers do not go below zero";
}

TEST(SiteEdit, CallersCheckRefusesAValidSite) {
  Fixture f("check");
  int calls = 0;
  const SiteCheck camera = [&](const site::Site& s) -> std::string {
    ++calls;
    return s.width_px == 768 && s.height_px == 576 ? "" : "not the camera's size";
  };
  SiteSaveResult r = SaveSiteJson(f.path, SiteJson(2, 1920, 1080), false, camera);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, "not the camera's size");
  EXPECT_EQ(Slurp(f.path), f.before);
  r = SaveSiteJson(f.path, SiteJson(2, 1920, 1080), true, camera);
  EXPECT_FALSE(r.ok) << "a dry run is checked too";
  r = SaveSiteJson(f.path, SiteJson(2), false, camera);
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(calls, 3);
}

TEST(SiteEdit, MessagesNameTheFileNotItsFolder) {
  const std::string dir = TestDir("names");
  const std::string path = dir + "/site.yaml";
  std::ofstream(path) << "name: x\nimage_size_px: [768, 576]\nroads:\n  - id: r\n"
                         "    polygon_px: [[400, 100], [600, 300], [600, 100], [400, 300]]\n";
  const json j = ReadSiteJson(path);
  EXPECT_FALSE(j.contains("path"));
  EXPECT_EQ(j["file"], "site.yaml");
  EXPECT_EQ(j.dump().find(dir), std::string::npos) << j.dump();
  EXPECT_NE(j["error"].get<std::string>().find("site.yaml:"), std::string::npos) << j.dump();
  const SiteSaveResult r =
      SaveSiteJson(path, {{"roads", {{{"id", "r"}, {"polygon_px", {{1, 1}}}}}}}, false);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error.find(dir), std::string::npos) << r.error;
}

TEST(AtomicFile, WritesVerifiesAndReplaces) {
  const std::string dir = TestDir("atomic");
  const std::string path = dir + "/f.txt";
  std::ofstream(path) << "old";
  chmod(path.c_str(), 0640);
  EXPECT_EQ(WriteFileAtomically(path, std::string(100000, 'n')), "");
  EXPECT_EQ(Slurp(path), std::string(100000, 'n'));
  struct stat st {};
  stat(path.c_str(), &st);
  EXPECT_EQ(st.st_mode & 0777, 0640u) << "the file keeps its mode";
  FaultyOps ops;
  ops.fail_after_bytes = 10;
  EXPECT_NE(WriteFileAtomically(path, "0123456789abcdef", &ops), "");
  EXPECT_EQ(Slurp(path), std::string(100000, 'n'));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

}  // namespace
}  // namespace p2cws::service
