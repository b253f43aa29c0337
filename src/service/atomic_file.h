// Replacing a file so that a full disk, a failing device or a crash never leaves a truncated or
// unverified file under its name (docs/SERVICE.md, "Dashboard": how the editor saves):
//
//   1. write FILE.tmp: every write() checked (short writes continued, errors reported), fsync(),
//      close() checked (NFS and some filesystems report a failed write only there);
//   2. read FILE.tmp back and compare it with the bytes meant, byte for byte;
//   3. the caller's check of the staged file (e.g. site::LoadSite), if any;
//   4. rename(FILE.tmp, FILE) (POSIX rename(2): atomic), fsync() the directory so that the
//      rename itself is durable;
//   5. read FILE back and compare once more: success is reported only for the bytes verified.
// Any failure removes FILE.tmp and leaves FILE as it was (up to step 4).
//
// The system calls go through FileOps, a seam the tests replace with one that fails after N
// bytes, on fsync or on close, or that silently drops bytes (tests/service/test_site_edit.cpp).
#pragma once

#include <sys/types.h>

#include <string>

namespace p2cws::service {

class FileOps {
 public:
  virtual ~FileOps() = default;
  virtual int Open(const std::string& path, int flags, mode_t mode);
  virtual ssize_t Write(int fd, const char* data, size_t size);
  virtual int Fsync(int fd);
  virtual int Close(int fd);
  virtual int Rename(const std::string& from, const std::string& to);
};

// The real system calls.
FileOps& SystemFileOps();

// Steps 1-2: `bytes` into `tmp_path` (created or truncated, mode 0644 before the umask, or the
// mode of `mode_from` when that file exists), durable and verified. "" on success, else the
// error (tmp_path removed).
std::string StageFile(const std::string& tmp_path, const std::string& bytes,
                      const std::string& mode_from, FileOps& ops);

// Steps 4-5: renames a staged file over `path`, syncs the directory, verifies `path` holds
// `bytes`. "" on success, else the error (the staged file removed when the rename failed).
std::string CommitFile(const std::string& tmp_path, const std::string& path,
                       const std::string& bytes, FileOps& ops);

// Steps 1-5 without a caller's check, through `path` + ".tmp"; ops null: SystemFileOps().
std::string WriteFileAtomically(const std::string& path, const std::string& bytes,
                                FileOps* ops = nullptr);

// The whole file, or false (and `error` set) when it cannot be read.
bool ReadWholeFile(const std::string& path, std::string* bytes, std::string* error);

}  // namespace p2cws::service
