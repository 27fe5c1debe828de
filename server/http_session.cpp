#include "server/http_session.hpp"

#include <chrono>
#include <memory>
#include <optional>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <spdlog/spdlog.h>

#include "server/http_routes.hpp"
#include "server/web_assets.hpp"
#include "server/ws_session.hpp"

namespace legik::server {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;

constexpr auto kRequestTimeout = std::chrono::seconds(10);
constexpr std::size_t kBodyLimit = 64 * 1024;

using Response = http::response<http::string_body>;

// Boost 1.74's beast::string_view is boost::string_view.
std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }
beast::string_view bsv(std::string_view s) { return {s.data(), s.size()}; }

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, const asio::ip::address& peer, ServerContext& ctx)
      : stream_(std::move(socket)), ctx_(ctx), peer_(peer) {
    ++ctx_.http_sessions;
    ++ctx_.http_per_address[peer_];
  }
  ~HttpSession() {
    --ctx_.http_sessions;
    const auto it = ctx_.http_per_address.find(peer_);
    if (it != ctx_.http_per_address.end() && --it->second == 0) ctx_.http_per_address.erase(it);
  }
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;

  void do_read() {
    parser_.emplace();
    parser_->body_limit(kBodyLimit);
    stream_.expires_after(kRequestTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                       self->on_read(ec);
                     });
  }

 private:
  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream) return shutdown();
    if (ec) {
      if (ec != beast::error::timeout && ec != asio::error::operation_aborted) {
        ++ctx_.metrics.counters.malformed_input;
        spdlog::debug("http read: {}", ec.message());
      }
      return;
    }
    HttpRequest req = parser_->release();
    if (const std::string_view host = sv(req[http::field::host]); !host_allowed(host, ctx_.options.allowed_hosts)) {
      ++ctx_.metrics.counters.http_rejected_host;
      spdlog::info("refused a request for Host '{}' (421): not an IP address, localhost or outputs.allowed_hosts", host);
      Response res = text_response(req, http::status::misdirected_request,
                                   fmt::format("Host '{}' is not served here (add it to outputs.allowed_hosts or "
                                               "--allow-host)\n", host));
      res.keep_alive(false);
      return respond(req, std::move(res));
    }
    if (beast::websocket::is_upgrade(req)) return upgrade(std::move(req));
    respond(req, route(req));
  }

  void upgrade(HttpRequest req) {
    const std::string_view origin = sv(req[http::field::origin]);
    const std::string_view host = sv(req[http::field::host]);
    const std::string_view protocols = sv(req[http::field::sec_websocket_protocol]);
    std::optional<Response> refusal;
    if (req.target() != "/stream") {
      refusal = text_response(req, http::status::not_found, "WebSocket stream is at /stream\n");
    } else if (ctx_.stopping) {
      refusal = text_response(req, http::status::service_unavailable, "server is shutting down\n");
    } else if (!origin_allowed(origin, host, ctx_.options.allowed_origins)) {
      refusal = text_response(req, http::status::forbidden,
                              fmt::format("origin '{}' is not allowed\n", origin));
    } else if (!protocols.empty() && !offers_subprotocol(protocols, kSubprotocol)) {
      refusal = text_response(req, http::status::bad_request,
                              fmt::format("subprotocol {} required\n", kSubprotocol));
    } else if (ctx_.metrics.counters.clients >= ctx_.options.max_clients) {
      refusal = text_response(req, http::status::service_unavailable,
                              fmt::format("client limit ({}) reached\n", ctx_.options.max_clients));
    }
    if (refusal) {
      ++ctx_.metrics.counters.clients_rejected;
      spdlog::info("refused WebSocket upgrade ({}): {}", refusal->result_int(), refusal->body());
      refusal->keep_alive(false);
      return respond(req, std::move(*refusal));
    }
    start_ws_session(stream_.release_socket(), std::move(req), !protocols.empty(), ctx_);
  }

  Response text_response(const HttpRequest& req, http::status status, std::string body,
                         std::string_view type = "text/plain; charset=utf-8") const {
    Response res{status, req.version()};
    res.set(http::field::server, ctx_.server_name);
    res.set(http::field::content_type, bsv(type));
    res.set(http::field::cache_control, "no-store");
    res.keep_alive(req.keep_alive());
    res.body() = std::move(body);
    res.prepare_payload();
    return res;
  }

  // The dashboard's files: revalidated on every load (ETag), never sniffed, scripts and
  // connections limited to this server.
  Response asset_response(const HttpRequest& req, const WebAsset& asset) const {
    const bool fresh = sv(req[http::field::if_none_match]) == asset.etag;
    Response res = text_response(req, fresh ? http::status::not_modified : http::status::ok,
                                 fresh ? std::string() : std::string(asset.body), asset.content_type);
    res.set(http::field::cache_control, "no-cache");
    res.set(http::field::etag, bsv(asset.etag));
    res.set("Content-Security-Policy", bsv(dashboard_csp(sv(req[http::field::host]))));
    res.set("X-Content-Type-Options", "nosniff");
    res.set("Referrer-Policy", "no-referrer");
    return res;
  }

  Response route(const HttpRequest& req) {
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      Response res = text_response(req, http::status::method_not_allowed, "only GET\n");
      res.set(http::field::allow, "GET, HEAD");
      return res;
    }
    const std::string_view target = sv(req.target());
    const std::string_view path = target.substr(0, target.find('?'));
    if (path == "/health") {
      return text_response(req, http::status::ok, health_json(ctx_), "application/json");
    }
    if (path == "/metrics") {
      ctx_.sync_counters();
      const auto clients = ctx_.publisher.client_stats();
      return text_response(req, http::status::ok, prometheus_text(ctx_.metrics, clients),
                           "text/plain; version=0.0.4; charset=utf-8");
    }
    if (WebAsset asset; find_web_asset(path, asset)) return asset_response(req, asset);
    return text_response(req, http::status::not_found,
                         fmt::format("no such resource: {} (try /, /health, /metrics, /stream)\n", path));
  }

  void respond(const HttpRequest& req, Response res) {
    if (req.method() == http::verb::head) {
      res.body().clear();
      res.prepare_payload();  // keeps Content-Length of the GET body out: HEAD sends none
    }
    res_ = std::make_shared<Response>(std::move(res));
    http::async_write(stream_, *res_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (!self->res_->keep_alive()) return self->shutdown();
      self->res_.reset();
      self->do_read();
    });
  }

  void shutdown() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<Response> res_;
  ServerContext& ctx_;
  asio::ip::address peer_;
};

}  // namespace

void start_http_session(tcp::socket socket, ServerContext& ctx) {
  boost::system::error_code ec;
  const tcp::endpoint peer = socket.remote_endpoint(ec);
  if (ec) return;  // already gone
  const auto it = ctx.http_per_address.find(peer.address());
  const std::size_t from_peer = it == ctx.http_per_address.end() ? 0 : it->second;
  if (ctx.http_sessions >= ctx.options.max_http_connections || from_peer >= ctx.options.max_http_per_address) {
    // Slowloris and connection floods: each connection has 10 s to send its request; past the
    // limits new ones are closed at once (a browser's dashboard needs about 6).
    ++ctx.metrics.counters.http_connections_rejected;
    spdlog::debug("closed a connection from {}: {} HTTP connections open, {} from it", peer.address().to_string(),
                  ctx.http_sessions, from_peer);
    socket.close(ec);
    return;
  }
  std::make_shared<HttpSession>(std::move(socket), peer.address(), ctx)->do_read();
}

}  // namespace legik::server
