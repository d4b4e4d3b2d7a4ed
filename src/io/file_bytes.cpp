#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "fpps/io.h"

namespace fpps {

std::string readFileBytes(const std::string& path, std::size_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw IoError(path + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw IoError(path + ": is a directory, not a file");
  if (!S_ISREG(st.st_mode)) throw IoError(path + ": not a regular file");
  if (std::size_t(st.st_size) > max_bytes)
    throw IoError(path + ": file too large (" + std::to_string(st.st_size) + " bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::string bytes(std::size_t(st.st_size), '\0');
  in.read(bytes.data(), std::streamsize(bytes.size()));
  if (std::size_t(in.gcount()) != bytes.size()) throw IoError(path + ": read failed");
  return bytes;
}

}  // namespace fpps
