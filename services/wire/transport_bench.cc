// Cost of moving a default-size belief (S = 1000 samples, d = 6) through the
// transport on memq://: encode, publish, dispatch, decode.
#include <benchmark/benchmark.h>

#include "services/wire/channels.h"
#include "services/wire/transport.h"

namespace cred {
namespace {

belief_t DefaultBelief() {
  belief_t m{};
  m.header = HeaderStamper("bench").Make("session", 3);
  m.num_samples = 1000;
  m.dim = 6;
  m.samples.assign(1000, std::vector<float>(6, 0.1f));
  m.mean.assign(6, 0.1);
  return m;
}

void BM_MemqBeliefRoundTrip(benchmark::State& state) {
  LcmTransport transport("memq://");
  int64_t received = 0;
  transport.Subscribe<belief_t>(channels::kBelief,
                                [&](const belief_t& m, const RawView&) { received += m.num_samples; });
  const belief_t belief = DefaultBelief();
  for (auto _ : state) {
    transport.Publish(channels::kBelief, belief);
    transport.HandleOnce(0);
  }
  if (received != 1000 * static_cast<int64_t>(state.iterations())) state.SkipWithError("lost messages");
  state.SetBytesProcessed(state.iterations() * belief.getEncodedSize());
}
BENCHMARK(BM_MemqBeliefRoundTrip);

void BM_DecodeBelief(benchmark::State& state) {
  const belief_t belief = DefaultBelief();
  std::vector<uint8_t> bytes(static_cast<size_t>(belief.getEncodedSize()));
  belief.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  const RawView raw{channels::kBelief, bytes.data(), bytes.size(), 0};
  for (auto _ : state) {
    belief_t decoded{};
    benchmark::DoNotOptimize(DecodeMessage(raw, &decoded));
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(bytes.size()));
}
BENCHMARK(BM_DecodeBelief);

}  // namespace
}  // namespace cred

BENCHMARK_MAIN();
