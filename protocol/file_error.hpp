#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace legik {

//! A file that cannot be read: the message names the file, the byte offset (or line) and the fault.
class FileError : public std::runtime_error {
 public:
  FileError(const std::string& file, const std::string& what,
            std::optional<std::uint64_t> offset = std::nullopt)
      : std::runtime_error(format(file, what, offset)), file_(file), offset_(offset) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::optional<std::uint64_t> offset() const noexcept { return offset_; }

 private:
  static std::string format(const std::string& file, const std::string& what,
                            std::optional<std::uint64_t> offset) {
    std::string s = file + ": ";
    if (offset) s += "at byte " + std::to_string(*offset) + ": ";
    return s + what;
  }
  std::string file_;
  std::optional<std::uint64_t> offset_;
};

}  // namespace legik
