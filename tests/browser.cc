#include "tests/browser.h"

// Eigen-free, but keep httplib.h after the standard headers: it pulls in
// <resolv.h>, whose _res macro breaks headers included after it.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <httplib.h>

extern char** environ;

namespace cred::testing {
namespace {

using json = nlohmann::json;

bool Executable(const char* path) { return access(path, X_OK) == 0; }

std::string Base64Decode(const std::string& in) {
  static const std::string alphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int bits = 0, value = 0;
  for (char c : in) {
    const size_t v = alphabet.find(c);
    if (v == std::string::npos) continue;  // '=' and line breaks
    value = (value << 6) | static_cast<int>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((value >> bits) & 0xff));
    }
  }
  return out;
}

}  // namespace

// ------------------------------------------------------------- ChildProcess

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& log_path)
    : log_path_(log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int rc = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
}

ChildProcess::~ChildProcess() {
  if (Wait(0) < 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
  }
}

int ChildProcess::Wait(int timeout_ms) {
  if (status_ >= 0) return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      status_ = status;
      return Wait(0);
    }
    if (std::chrono::steady_clock::now() >= deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void ChildProcess::Signal(int sig) { kill(pid_, sig); }

std::string ChildProcess::Output() const {
  std::ifstream in(log_path_);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t size = sizeof address;
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) != 0) {
    close(fd);
    throw std::runtime_error("no free TCP port on 127.0.0.1");
  }
  close(fd);
  return ntohs(address.sin_port);
}

// ------------------------------------------------------------------ Browser

std::unique_ptr<Browser> Browser::Start(std::string* why) {
  const char* chromium = "/usr/bin/chromium";
  const char* chromedriver = "/usr/bin/chromedriver";
  if (!Executable(chromium) || !Executable(chromedriver)) {
    *why = "Debian's chromium and chromium-driver are not installed (deploy/setup.sh test installs them)";
    return nullptr;
  }
  std::unique_ptr<Browser> b(new Browser());
  const int port = FreePort();
  char dir_template[] = "/tmp/cred_browser_XXXXXX";
  const std::string dir = mkdtemp(dir_template);
  b->driver_ = std::make_unique<ChildProcess>(
      std::vector<std::string>{chromedriver, "--port=" + std::to_string(port)},
      dir + "/chromedriver.log");
  b->client_ = std::make_unique<httplib::Client>("127.0.0.1", port);
  b->client_->set_read_timeout(120);
  bool ready = false;
  for (int i = 0; i < 100 && !ready; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (auto r = b->client_->Get("/status"); r && r->status == 200) {
      ready = json::parse(r->body, nullptr, false).value("/value/ready"_json_pointer, false);
    }
  }
  if (!ready) {
    *why = "chromedriver did not become ready: " + b->driver_->Output();
    return nullptr;
  }
  const json capabilities = {
      {"capabilities",
       {{"alwaysMatch",
         {{"browserName", "chrome"},
          {"goog:chromeOptions",
           {{"binary", chromium},
            {"args",
             {"--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1400,1000", "--user-data-dir=" + dir + "/profile"}}}}}}}}};
  auto r = b->client_->Post("/session", capabilities.dump(), "application/json");
  if (!r || r->status != 200) {
    *why = "Chromium did not start under chromedriver: " + (r ? r->body : std::string("no reply"));
    return nullptr;
  }
  b->session_ = json::parse(r->body).at("value").at("sessionId").get<std::string>();
  return b;
}

Browser::~Browser() {
  if (!session_.empty() && client_) client_->Delete("/session/" + session_);
}

json Browser::Command(const std::string& method, const std::string& path, const json& body) {
  const std::string url = "/session/" + session_ + path;
  httplib::Result r = method == "GET" ? client_->Get(url)
                                      : client_->Post(url, body.dump(), "application/json");
  if (!r) throw std::runtime_error("WebDriver " + method + " " + path + ": no reply");
  const json reply = json::parse(r->body, nullptr, false);
  if (r->status != 200) {
    throw std::runtime_error("WebDriver " + method + " " + path + ": " + r->body.substr(0, 500));
  }
  return reply.value("value", json());
}

void Browser::Go(const std::string& url) { Command("POST", "/url", {{"url", url}}); }

void Browser::Refresh() { Command("POST", "/refresh"); }

json Browser::Run(const std::string& script, const json& args) {
  return Command("POST", "/execute/sync", {{"script", script}, {"args", args}});
}

bool Browser::WaitFor(const std::string& expression, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    if (Run("return !!(" + expression + ");") == json(true)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string Browser::ElementId(const std::string& css) {
  const json element = Command("POST", "/element", {{"using", "css selector"}, {"value", css}});
  // The W3C element reference key.
  return element.at("element-6066-11e4-a52e-4f735466cecf").get<std::string>();
}

void Browser::Click(const std::string& css) { Command("POST", "/element/" + ElementId(css) + "/click"); }

void Browser::DoubleClick(const std::string& css) {
  const json origin = {{"element-6066-11e4-a52e-4f735466cecf", ElementId(css)}};
  const json pointer = {
      {"type", "pointer"},
      {"id", "mouse"},
      {"parameters", {{"pointerType", "mouse"}}},
      {"actions",
       {{{"type", "pointerMove"}, {"origin", origin}, {"x", 0}, {"y", 0}},
        {{"type", "pointerDown"}, {"button", 0}},
        {{"type", "pointerUp"}, {"button", 0}},
        {{"type", "pointerDown"}, {"button", 0}},
        {{"type", "pointerUp"}, {"button", 0}}}}};
  Command("POST", "/actions", {{"actions", {pointer}}});
}

void Browser::Key(const std::string& key) {
  const json keys = {{"type", "key"},
                     {"id", "keyboard"},
                     {"actions", {{{"type", "keyDown"}, {"value", key}}, {{"type", "keyUp"}, {"value", key}}}}};
  Command("POST", "/actions", {{"actions", {keys}}});
}

void Browser::Screenshot(const std::string& path) {
  const std::string png = Base64Decode(Command("GET", "/screenshot").get<std::string>());
  std::ofstream out(path, std::ios::binary);
  out << png;
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace cred::testing
