#include "service/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace p2cws::service {
namespace {

std::string Errno(const std::string& what, const std::string& path, int err) {
  return what + " '" + path + "': " + std::strerror(err);
}

std::string DirOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// Every byte, continuing after short writes and EINTR; "" or the error.
std::string WriteAll(int fd, const std::string& bytes, const std::string& path, FileOps& ops) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ops.Write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Errno("cannot write", path, errno);
    if (n == 0) return "cannot write '" + path + "': no progress (device full?)";
    done += static_cast<size_t>(n);
  }
  return "";
}

std::string Verify(const std::string& path, const std::string& bytes) {
  std::string back, error;
  if (!ReadWholeFile(path, &back, &error)) return error;
  if (back != bytes) {
    return "'" + path + "' does not hold what was written (" + std::to_string(back.size()) +
           " of " + std::to_string(bytes.size()) + " bytes read back, contents differ)";
  }
  return "";
}

std::string SyncDirectory(const std::string& dir, FileOps& ops) {
  const int fd = ops.Open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC, 0);
  if (fd < 0) return Errno("cannot open directory", dir, errno);
  const int rc = ops.Fsync(fd);
  const int err = errno;
  ops.Close(fd);
  return rc == 0 ? "" : Errno("cannot sync directory", dir, err);
}

}  // namespace

int FileOps::Open(const std::string& path, int flags, mode_t mode) {
  return ::open(path.c_str(), flags, mode);
}
ssize_t FileOps::Write(int fd, const char* data, size_t size) { return ::write(fd, data, size); }
int FileOps::Fsync(int fd) { return ::fsync(fd); }
int FileOps::Close(int fd) { return ::close(fd); }
int FileOps::Rename(const std::string& from, const std::string& to) {
  return std::rename(from.c_str(), to.c_str());
}

FileOps& SystemFileOps() {
  static FileOps ops;
  return ops;
}

bool ReadWholeFile(const std::string& path, std::string* bytes, std::string* error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    *error = Errno("cannot read", path, errno);
    return false;
  }
  bytes->clear();
  char buf[65536];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      *error = Errno("cannot read", path, errno);
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    bytes->append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return true;
}

std::string StageFile(const std::string& tmp_path, const std::string& bytes,
                      const std::string& mode_from, FileOps& ops) {
  mode_t mode = 0644;
  struct stat st {};
  if (!mode_from.empty() && ::stat(mode_from.c_str(), &st) == 0) mode = st.st_mode & 0777;
  const int fd = ops.Open(tmp_path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  if (fd < 0) return Errno("cannot create", tmp_path, errno);
  std::string error = WriteAll(fd, bytes, tmp_path, ops);
  if (error.empty() && ops.Fsync(fd) != 0) error = Errno("cannot sync", tmp_path, errno);
  // close() is checked even after an error: it can be where a deferred write error shows.
  if (ops.Close(fd) != 0 && error.empty()) error = Errno("cannot close", tmp_path, errno);
  if (error.empty()) error = Verify(tmp_path, bytes);
  if (!error.empty()) ::unlink(tmp_path.c_str());
  return error;
}

std::string CommitFile(const std::string& tmp_path, const std::string& path,
                       const std::string& bytes, FileOps& ops) {
  if (ops.Rename(tmp_path, path) != 0) {
    std::string error = Errno("cannot replace", path, errno);
    ::unlink(tmp_path.c_str());
    return error;
  }
  std::string error = SyncDirectory(DirOf(path), ops);
  if (!error.empty()) return error + " (the file was replaced but may not survive a power loss)";
  return Verify(path, bytes);
}

std::string WriteFileAtomically(const std::string& path, const std::string& bytes, FileOps* ops) {
  FileOps& o = ops ? *ops : SystemFileOps();
  const std::string tmp = path + ".tmp";
  std::string error = StageFile(tmp, bytes, path, o);
  if (!error.empty()) return error;
  return CommitFile(tmp, path, bytes, o);
}

}  // namespace p2cws::service
