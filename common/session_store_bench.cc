// Cost of committing one round (row + raw messages, one synchronous
// transaction) to a SQLite file: the recorder's work per round.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "common/session_store.h"

namespace cred {
namespace {

void BM_CommitRound(benchmark::State& state) {
  const int num_messages = static_cast<int>(state.range(0));
  const size_t message_bytes = static_cast<size_t>(state.range(1));
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("cred_store_bench_" + std::to_string(getpid()) + ".db"))
                               .string();
  {
    SessionStore store = SessionStore::Open(path);
    SessionRecord session;
    session.id = "bench";
    session.domain = "navigation";
    session.method = "CRED";
    session.feature_names = {"f0", "f1", "f2", "f3", "f4", "f5"};
    session.theta_dim = 3;
    store.UpsertSession(session);

    RoundRecord round;
    round.session_id = "bench";
    round.method = "CRED";
    round.theta = Eigen::Vector3d(0.1, 0.2, 0.3);
    for (Trajectory* t : {&round.a, &round.b}) {
      t->features = Eigen::VectorXd::Constant(6, 0.3);
      for (int i = 0; i < 300; ++i) {
        t->path.emplace_back(-122.27 + 1e-4 * i, 37.8 + 1e-4 * i);
        t->states.push_back(5'000'000'000 + i);
      }
    }
    round.belief_mean = Eigen::VectorXd::Constant(6, 0.1);
    std::vector<RawMessage> raw(static_cast<size_t>(num_messages));
    int r = 0;
    for (auto _ : state) {
      round.round = r;
      for (int i = 0; i < num_messages; ++i) {
        raw[i].session_id = "bench";
        raw[i].round = r;
        raw[i].channel = "CRED_PLAN_RESULT";
        raw[i].bytes.assign(message_bytes, static_cast<uint8_t>(i));
        raw[i].bytes[0] = static_cast<uint8_t>(r);
        raw[i].bytes[1] = static_cast<uint8_t>(r >> 8);
        raw[i].bytes[2] = static_cast<uint8_t>(r >> 16);
      }
      store.CommitRound(round, raw);
      ++r;
    }
    state.SetBytesProcessed(state.iterations() * num_messages * static_cast<int64_t>(message_bytes));
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
}
// A navigation round: belief, requests, results, query, preference, round.
BENCHMARK(BM_CommitRound)->Args({10, 15000})->Args({30, 50000})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
