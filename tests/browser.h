#pragma once
// A real browser for the web collector's tests and latency tool: Debian's
// headless Chromium driven by chromedriver over the W3C WebDriver protocol
// (HTTP + JSON). Clicks and keys go through WebDriver actions, so the page
// sees them as a person's input events.
//
//   std::string why;
//   auto browser = Browser::Start(&why);   // nullptr (and why) when Chromium cannot start
//   browser->Go("http://127.0.0.1:8080/");
//   browser->WaitFor("document.querySelector('#query').dataset.round === '1'", 60000);
//   browser->Click("#choose-a");

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <sys/types.h>

namespace httplib {
class Client;
}

namespace cred::testing {

// A child process with its output in a file; killed (SIGKILL) when destroyed.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  // The exit status once it has exited within timeout_ms, else -1.
  int Wait(int timeout_ms);
  void Signal(int sig);
  std::string Output() const;  // what it wrote so far

 private:
  pid_t pid_ = -1;
  int status_ = -1;
  std::string log_path_;
};

class Browser {
 public:
  // Starts chromedriver and a headless Chromium session; nullptr with *why
  // when either is missing or cannot start here.
  static std::unique_ptr<Browser> Start(std::string* why);
  ~Browser();

  void Go(const std::string& url);
  void Refresh();
  // Runs a script (its `return` value comes back) with arguments.
  nlohmann::json Run(const std::string& script, const nlohmann::json& args = nlohmann::json::array());
  // Polls a JavaScript expression until it is true; false after timeout_ms.
  bool WaitFor(const std::string& expression, int timeout_ms);
  // A person's click on the element the CSS selector finds.
  void Click(const std::string& css);
  // A person's double click.
  void DoubleClick(const std::string& css);
  // A key press ("a", or a WebDriver key such as "\uE012" for the left arrow).
  void Key(const std::string& key);
  // A PNG screenshot of the viewport, written to path.
  void Screenshot(const std::string& path);

 private:
  Browser() = default;
  nlohmann::json Command(const std::string& method, const std::string& path,
                         const nlohmann::json& body = nlohmann::json::object());
  std::string ElementId(const std::string& css);

  std::unique_ptr<ChildProcess> driver_;
  std::unique_ptr<httplib::Client> client_;
  std::string session_;
};

// A TCP port that was free a moment ago on 127.0.0.1.
int FreePort();

}  // namespace cred::testing
