#include "tools/output_set.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <set>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

#include "tools/commands.hpp"

namespace legik::cli {
namespace {

std::filesystem::path temp_name(const std::filesystem::path& path) {
  auto t = path;
  t += ".legik-tmp-" + std::to_string(::getpid());
  return t;
}

//! Writes `bytes` to `path` and fsyncs it, so that the rename that publishes it can never
//! expose a file whose data is not on disk yet (a crash after the rename leaves the old file or
//! the complete new one, never a truncated one).
void write_all(const std::filesystem::path& path, std::span<const std::byte> bytes, const std::filesystem::path& shown) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw UsageError("cannot write " + shown.string() + ": " + std::strerror(errno));
  const auto* data = reinterpret_cast<const char*>(bytes.data());
  std::size_t done = 0;
  int err = 0;
  while (done < bytes.size() && err == 0) {
    const ssize_t n = ::write(fd, data + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno != EINTR) {
      err = errno;
    }
  }
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(path.c_str());
    throw UsageError("cannot write " + shown.string() + ": " + std::strerror(err));
  }
}

//! Makes the renames into `dir` durable (best effort: some file systems refuse fsync on a
//! directory, and the files themselves are already complete on disk).
void sync_directory(const std::filesystem::path& dir) noexcept {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

OutputSet::~OutputSet() { remove_temps(); }

void OutputSet::probe(const std::filesystem::path& path) {
  const auto temp = temp_name(path);
  write_all(temp, {}, path);
  std::error_code ec;
  std::filesystem::remove(temp, ec);
}

void OutputSet::add(const std::filesystem::path& path, std::string text) {
  entries_.push_back({path, temp_name(path), std::move(text), {}});
}

void OutputSet::add(const std::filesystem::path& path, std::vector<std::byte> bytes) {
  entries_.push_back({path, temp_name(path), {}, std::move(bytes)});
}

void OutputSet::commit() {
  try {
    for (const Entry& e : entries_) {
      write_all(e.temp, e.bytes.empty() ? std::as_bytes(std::span(e.text)) : std::span<const std::byte>(e.bytes), e.path);
    }
  } catch (...) {
    remove_temps();
    throw;
  }
  for (const Entry& e : entries_) {
    std::error_code ec;
    std::filesystem::rename(e.temp, e.path, ec);
    if (ec) {
      remove_temps();
      throw UsageError("cannot write " + e.path.string() + ": " + ec.message());
    }
  }
  std::set<std::filesystem::path> dirs;
  for (const Entry& e : entries_) dirs.insert(e.path.parent_path());
  for (const auto& d : dirs) sync_directory(d);
  entries_.clear();
}

void OutputSet::remove_temps() noexcept {
  for (const Entry& e : entries_) {
    std::error_code ec;
    std::filesystem::remove(e.temp, ec);
  }
}

}  // namespace legik::cli
