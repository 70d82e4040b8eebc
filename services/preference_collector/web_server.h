#pragma once
// The web collector's HTTP server: cpp-httplib (Debian's libcpp-httplib-dev)
// on its own thread, handing every request to a WebPage. Listens on
// 127.0.0.1 unless told otherwise: opening the page to a lab network is an
// explicit choice (docs/web-collector.md).

#include <memory>
#include <string>
#include <thread>

#include "services/preference_collector/web_page.h"

namespace httplib {
class Server;
}

namespace cred {

class WebServer {
 public:
  struct Options {
    std::string listen = "127.0.0.1";  // address to bind; 0.0.0.0 opens it to the network
    int port = 8080;                   // 0: any free port (see port())
  };

  // Binds and starts serving page. Throws InvalidArgument naming the address
  // when it cannot bind (port in use, address not on this host).
  WebServer(WebPage& page, Options options);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  int port() const { return port_; }
  // http://HOST:PORT/ as a participant's browser opens it.
  std::string url() const;

 private:
  Options options_;
  std::unique_ptr<httplib::Server> server_;
  int port_ = 0;
  std::thread thread_;
};

}  // namespace cred
