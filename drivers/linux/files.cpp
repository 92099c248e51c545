#include "drivers/linux/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace gatsbi::linux_io {

FileText readTextFile(const std::string& path, std::size_t max_bytes) {
  FileText r;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    r.error = "cannot open " + path + ": " + std::strerror(errno);
    return r;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    r.error = path + " is not a regular file";
    ::close(fd);
    return r;
  }
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    r.error = path + " is larger than " + std::to_string(max_bytes) + " bytes";
    ::close(fd);
    return r;
  }
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got != text.size()) {
    r.error = "short read from " + path;
    return r;
  }
  r.text = std::move(text);
  return r;
}

std::string makeDirectories(const std::string& path) {
  if (path.empty()) return {};
  std::string partial;
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    partial = path.substr(0, pos);
    if (partial.empty()) continue;
    if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
      return "cannot create " + partial + ": " + std::strerror(errno);
    }
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return path + " is not a directory";
  return {};
}

}  // namespace gatsbi::linux_io

namespace gatsbi::linux_io {
std::string nextFreePath(const std::string& dir, const std::string& stem, const std::string& ext) {
  char name[64];
  for (int i = 1; i <= 9999; ++i) {
    std::snprintf(name, sizeof name, "/%s-%04d%s", stem.c_str(), i, ext.c_str());
    std::string path = dir + name;
    if (::access(path.c_str(), F_OK) != 0) return path;
  }
  return {};
}
}  // namespace gatsbi::linux_io
