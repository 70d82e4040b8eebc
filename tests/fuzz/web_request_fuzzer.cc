// The web collector's request handling (services/preference_collector/
// web_page.h), as its HTTP server calls it: any method, path and body, in
// any order, against a page that shows a round, waits, ends or starts over.
// Every reply must be one of the statuses the page uses, and a JSON reply
// must be JSON; a crash or sanitizer report is a bug.
//
// Input: requests separated by '\0'; each is one byte (its low two bits the
// method, its next two what the page does first), then "PATH\nBODY".

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "services/preference_collector/web_page.h"

namespace {

cred::WebQuery Query(int round) {
  cred::WebQuery q;
  q.round = round;
  q.num_rounds = 6;
  q.svg_a = "<svg/>";
  q.svg_b = "<svg/>";
  q.features = {{"length", "km", 1.0, 2.0}};
  return q;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* const kMethods[] = {"GET", "POST", "HEAD", "DELETE"};
  cred::WebPage page;
  int round = 1;
  page.Show(Query(round));
  std::string_view input(reinterpret_cast<const char*>(data), size);
  for (int n = 0; n < 32 && !input.empty(); ++n) {
    const size_t end = input.find('\0');
    const std::string_view request = input.substr(0, end);
    input = end == std::string_view::npos ? std::string_view() : input.substr(end + 1);
    if (request.empty()) continue;
    const uint8_t op = static_cast<uint8_t>(request[0]);
    switch ((op >> 2) & 3) {
      case 1: page.Show(Query(++round)); break;
      case 2: page.ShowEnd("over"); break;
      case 3: page.NewSession(); break;
      default: break;
    }
    const std::string_view rest = request.substr(1);
    const size_t newline = rest.find('\n');
    const std::string path(rest.substr(0, newline));
    const std::string body(newline == std::string_view::npos ? "" : rest.substr(newline + 1));
    const cred::HttpReply reply = page.Handle(kMethods[op & 3], path, body);
    switch (reply.status) {
      case 200: case 400: case 404: case 405: case 409: break;
      default: std::abort();
    }
    if (reply.content_type == "application/json" &&
        nlohmann::json::parse(reply.body, nullptr, false).is_discarded()) {
      std::abort();
    }
  }
  page.WaitForAnswer(round, std::chrono::milliseconds(0));
  return 0;
}
