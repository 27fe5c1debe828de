#pragma once

// The dashboard's files (server/web/), compiled into legikd by cmake/embed_files.cmake, and the
// HTTP headers they are served with. Requests map to the embedded table only: no file system.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace legik::server {

//! One embedded file (generated table).
struct EmbeddedFile {
  const char* name;           //!< file name in server/web/, e.g. "dashboard.js"
  const unsigned char* data;  //!< its bytes
  std::size_t size;
  const char* sha1;           //!< hex SHA-1 of the bytes (the ETag)
};

//! Every file of server/web/, sorted by name (generated at build time).
[[nodiscard]] const std::vector<EmbeddedFile>& embedded_web_files();

//! A file as served over HTTP.
struct WebAsset {
  std::string_view body;
  std::string_view content_type;  //!< from the extension, with charset for text
  std::string etag;               //!< quoted strong ETag
};

//! Fills `out` with the asset of a request path ("/" is index.html) and returns true, or returns
//! false when there is none. Only exact names of the embedded table match.
[[nodiscard]] bool find_web_asset(std::string_view path, WebAsset& out);

//! The Content-Security-Policy of the dashboard: its own scripts and styles only, WebSocket and
//! fetch to the same host. `host` is the request's Host header (ignored unless it is a plain
//! host[:port]).
[[nodiscard]] std::string dashboard_csp(std::string_view host);

//! The content type for a file name's extension (application/octet-stream when unknown).
[[nodiscard]] std::string_view content_type_for(std::string_view name);

}  // namespace legik::server
