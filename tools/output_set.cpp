#include "tools/output_set.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

#include <unistd.h>

#include "tools/commands.hpp"

namespace legik::cli {
namespace {

std::filesystem::path temp_name(const std::filesystem::path& path) {
  auto t = path;
  t += ".legik-tmp-" + std::to_string(::getpid());
  return t;
}

void write_all(const std::filesystem::path& path, std::span<const std::byte> bytes, const std::filesystem::path& shown) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw UsageError("cannot write " + shown.string() + ": " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(path.c_str());
    throw UsageError("cannot write " + shown.string() + ": " + std::strerror(ok ? errno : err));
  }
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
  std::vector<std::byte> bytes(text.size());
  std::memcpy(bytes.data(), text.data(), text.size());
  add(path, std::move(bytes));
}

void OutputSet::add(const std::filesystem::path& path, std::vector<std::byte> bytes) {
  entries_.push_back({path, temp_name(path), std::move(bytes)});
}

void OutputSet::commit() {
  try {
    for (const Entry& e : entries_) write_all(e.temp, e.bytes, e.path);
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
  entries_.clear();
}

void OutputSet::remove_temps() noexcept {
  for (const Entry& e : entries_) {
    std::error_code ec;
    std::filesystem::remove(e.temp, ec);
  }
}

}  // namespace legik::cli
