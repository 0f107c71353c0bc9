// Run-time modules (io.h, OpenModule): the ROS bag reader and the MPI module are shared objects
// that the programs load only when they need them.
#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "rabrl/io.h"

namespace rabrl::io {

void* OpenModule(const std::string& file, const char* env_var, const std::string& built,
                 bool global_symbols, std::string* error) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv(env_var)) {
    candidates.push_back(env);
  } else {
    Dl_info self{};
    if (dladdr(reinterpret_cast<void*>(&OpenModule), &self) != 0 && self.dli_fname != nullptr &&
        self.dli_fname[0] == '/')
      candidates.push_back(DirName(self.dli_fname) + "/" + file);
    char exe[4096];
    const ssize_t len = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    if (len > 0) candidates.push_back(DirName(std::string(exe, len)) + "/" + file);
    candidates.push_back(built);
  }
  for (const std::string& c : candidates) {
    void* handle = dlopen(c.c_str(), RTLD_NOW | (global_symbols ? RTLD_GLOBAL : RTLD_LOCAL));
    if (handle != nullptr) return handle;
    const char* e = dlerror();
    *error = e != nullptr ? e : c + ": cannot be loaded";
  }
  return nullptr;
}

}  // namespace rabrl::io
