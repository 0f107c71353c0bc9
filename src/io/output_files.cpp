#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace fs = std::filesystem;

namespace {
struct Staged {
  std::string tmp, path;
};
struct Batch {
  std::vector<Staged> files;
  std::vector<std::string> made_dirs;  // created for this batch, outermost first
};
thread_local Batch* g_batch = nullptr;

std::string Why() { return std::strerror(errno); }

void WriteAll(int fd, const std::string& contents, const std::string& path) {
  std::size_t at = 0;
  while (at < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + at, contents.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error(path + ": write failed: " + Why());
    at += static_cast<std::size_t>(n);
  }
}

// The mode a new file gets from open(0666) under the process's umask (read by setting it and
// back: POSIX has no other way; the command line writes from one thread).
mode_t NewFileMode() {
  const mode_t m = ::umask(022);
  ::umask(m);
  return static_cast<mode_t>(0666 & ~m);
}

// Creates the missing folders of `dir`, recording them in the batch (when one is open).
void MakeParents(const std::string& dir) {
  std::vector<fs::path> missing;
  for (fs::path p = dir; !p.empty() && !fs::exists(p); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0777) != 0 && errno != EEXIST)
      throw Error(it->string() + ": cannot create directory: " + Why());
    if (g_batch) g_batch->made_dirs.push_back(it->string());
  }
}
}  // namespace

void WriteTextAtomic(const std::string& path, const std::string& contents) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    // A stream (/dev/null, /dev/stdout, a FIFO) is written through, never replaced.
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      const int fd = ::open(path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
      if (fd < 0) throw Error(path + ": cannot open for writing: " + Why());
      try {
        WriteAll(fd, contents, path);
      } catch (...) {
        ::close(fd);
        throw;
      }
      ::close(fd);
      return;
    }
    throw Error(path + (S_ISDIR(st.st_mode) ? ": is a directory"
                                            : ": is not a regular file; refusing to replace it"));
  }
  const std::string dir = DirName(path);
  MakeParents(dir);
  // The temporary: created exclusively with a random name in the destination folder (so that
  // the rename stays on one file system, and a planted file or link is never followed).
  std::string tmpl = dir + "/." + fs::path(path).filename().string() + ".tmp.XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw Error(path + ": cannot create a temporary file in " + dir + ": " + Why());
  try {
    WriteAll(fd, contents, path);
    if (::fsync(fd) != 0) throw Error(path + ": write failed: " + Why());
    if (::fchmod(fd, NewFileMode()) != 0) throw Error(path + ": cannot set permissions: " + Why());
  } catch (...) {
    ::close(fd);
    ::unlink(tmpl.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    ::unlink(tmpl.c_str());
    throw Error(path + ": write failed: " + Why());
  }
  if (g_batch) {
    g_batch->files.push_back({tmpl, path});
    return;
  }
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string why = Why();
    ::unlink(tmpl.c_str());
    throw Error(path + ": cannot rename temporary file into place: " + why);
  }
}

DirectWrites::DirectWrites() : saved_(g_batch) { g_batch = nullptr; }
DirectWrites::~DirectWrites() { g_batch = static_cast<Batch*>(saved_); }

OutputBatch::OutputBatch() {
  if (g_batch) return;  // joins the open batch: the outermost one commits
  g_batch = new Batch;
  owner_ = true;
}

void OutputBatch::Commit() {
  if (!owner_ || committed_) return;
  Batch* b = g_batch;
  for (std::size_t k = 0; k < b->files.size(); ++k)
    if (::rename(b->files[k].tmp.c_str(), b->files[k].path.c_str()) != 0) {
      const std::string message =
          b->files[k].path + ": cannot rename temporary file into place: " + Why();
      for (std::size_t j = k; j < b->files.size(); ++j) ::unlink(b->files[j].tmp.c_str());
      b->files.clear();
      throw Error(message);
    }
  b->files.clear();
  b->made_dirs.clear();
  committed_ = true;
}

OutputBatch::~OutputBatch() {
  if (!owner_) return;
  Batch* b = g_batch;
  g_batch = nullptr;
  for (const auto& f : b->files) ::unlink(f.tmp.c_str());
  for (auto it = b->made_dirs.rbegin(); it != b->made_dirs.rend(); ++it) ::rmdir(it->c_str());
  delete b;
}

}  // namespace rabrl::io
