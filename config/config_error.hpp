#pragma once

#include <stdexcept>
#include <string>

namespace legik {

//! A configuration value that cannot be used: the message starts with its JSON pointer path
//! (no prefix for the document as a whole, whose pointer is "").
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& path, const std::string& what)
      : std::runtime_error(path.empty() ? what : path + ": " + what), path_(path) {}
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace legik
