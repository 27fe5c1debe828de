#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace legik::cli {

//! The files of one run, published together: every file is first written in full to a temporary
//! name next to its target ("<name>.legik-tmp-<pid>") and fsynced, and only when all of them are
//! written are they renamed into place (then each directory is fsynced). A failure leaves no file under a final name that was not complete,
//! and removes the temporaries. Throws UsageError ("cannot write <file>: <reason>").
class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();

  //! Fails now (before any work) when `path` cannot be created: missing or unwritable directory.
  static void probe(const std::filesystem::path& path);

  void add(const std::filesystem::path& path, std::string text);
  void add(const std::filesystem::path& path, std::vector<std::byte> bytes);
  //! Writes all temporaries, then renames them over their targets.
  void commit();

 private:
  struct Entry {
    std::filesystem::path path;
    std::filesystem::path temp;
    std::string text;              //!< the content when added as text (kept as is: no copy)
    std::vector<std::byte> bytes;  //!< the content when added as bytes
  };
  void remove_temps() noexcept;
  std::vector<Entry> entries_;
};

}  // namespace legik::cli
