#include "services/wire/service_runner.h"

#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <semaphore.h>

#include "common/heap_retention.h"

namespace cred {
namespace {

sem_t g_stop;  // posted from the signal handler (sem_post is async-signal-safe)

void OnSignal(int) { sem_post(&g_stop); }

}  // namespace

void WaitForTerminationSignal() {
  while (sem_wait(&g_stop) != 0) {
  }
}

int RunService(const std::string& name, const std::function<void(Transport&)>& body,
               const TransportFlags& flags) {
  sem_init(&g_stop, 0, 0);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    // Before the service's domain and transport allocate: a planner worker
    // otherwise faults in its Box2D worlds' memory anew for every rollout.
    RetainFreedMemory();
    LcmTransport transport(TransportOptionsFromFlags(flags, kDefaultUdpmUrl));
    transport.Start();
    body(transport);
    transport.Stop();
    if (transport.authenticated()) {
      const MessageAuthenticator::Stats stats = transport.authentication_stats();
      spdlog::info("{}: accepted {} signed messages; dropped {} unsigned, {} wrongly signed, {} "
                   "replayed",
                   name, stats.accepted, stats.unsigned_messages, stats.bad_mac, stats.replayed);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
    return 1;
  }
  spdlog::info("{}: stopped", name);
  return 0;
}

}  // namespace cred
