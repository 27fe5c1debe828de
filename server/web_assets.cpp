#include "server/web_assets.hpp"

#include <algorithm>
#include <array>
#include <utility>

namespace legik::server {
namespace {

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// A Host header that is only host[:port] characters (names, IPv4, bracketed IPv6).
bool plain_host(std::string_view host) {
  return !host.empty() && host.size() <= 255 && std::all_of(host.begin(), host.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '-' || c == ':' || c == '[' || c == ']';
  });
}

}  // namespace

std::string_view content_type_for(std::string_view name) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 7> kTypes{{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".svg", "image/svg+xml"},
      {".json", "application/json"},
      {".png", "image/png"},
  }};
  for (const auto& [ext, type] : kTypes) {
    if (ends_with(name, ext)) return type;
  }
  return "application/octet-stream";
}

bool find_web_asset(std::string_view path, WebAsset& out) {
  if (path == "/") path = "/index.html";
  if (path.size() < 2 || path.front() != '/') return false;
  const std::string_view name = path.substr(1);
  for (const EmbeddedFile& f : embedded_web_files()) {
    if (name != f.name) continue;
    out.body = {reinterpret_cast<const char*>(f.data), f.size};
    out.content_type = content_type_for(name);
    out.etag = std::string("\"") + f.sha1 + "\"";
    return true;
  }
  return false;
}

std::string dashboard_csp(std::string_view host) {
  std::string connect = "'self'";
  if (plain_host(host)) {
    connect += " ws://";
    connect += host;
  }
  return "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; connect-src " +
         connect + "; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";
}

}  // namespace legik::server
