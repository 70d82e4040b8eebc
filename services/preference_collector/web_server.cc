#include "services/preference_collector/web_server.h"

#include <chrono>

// Before httplib.h: it pulls in <resolv.h>, whose _res macro breaks Eigen's
// headers (included by check.h) when they come after it.
#include "common/check.h"

#include <httplib.h>

namespace cred {

WebServer::WebServer(WebPage& page, Options options)
    : options_(std::move(options)), server_(std::make_unique<httplib::Server>()) {
  CRED_CHECK_ARG(options_.port >= 0 && options_.port <= 65535,
                 "web port must be in 0..65535, got " << options_.port);
  // Answers and page requests are small; a larger body is not ours.
  server_->set_payload_max_length(64 * 1024);
  server_->set_read_timeout(5);
  server_->set_write_timeout(5);
  const auto handle = [&page](const httplib::Request& request, httplib::Response& response) {
    const HttpReply reply = page.Handle(request.method, request.path, request.body);
    response.status = reply.status;
    response.set_header("Cache-Control", "no-store");
    response.set_content(reply.body, reply.content_type.c_str());
  };
  server_->Get(".*", handle);
  server_->Post(".*", handle);
  if (options_.port == 0) {
    port_ = server_->bind_to_any_port(options_.listen);
    CRED_CHECK_ARG(port_ > 0, "the web collector cannot listen on " << options_.listen);
  } else {
    CRED_CHECK_ARG(server_->bind_to_port(options_.listen, options_.port),
                   "the web collector cannot listen on " << options_.listen << ":" << options_.port
                       << " (in use by another program, or not an address of this host)");
    port_ = options_.port;
  }
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // stop() before the loop runs would not end it: wait until it does.
  while (!server_->is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

WebServer::~WebServer() {
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string WebServer::url() const {
  const std::string host = options_.listen == "0.0.0.0" ? "127.0.0.1" : options_.listen;
  return "http://" + host + ":" + std::to_string(port_) + "/";
}

}  // namespace cred
