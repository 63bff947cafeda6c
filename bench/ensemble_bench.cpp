// The per-task cost of the ensembles (docs/ensembles.md): one ROA point (a 10 h nominal run, record only), one Monte
// Carlo sample of the paper's default dispersions (re-parse, trim, design and run), and the throughput of a batch
// of samples on 1 and 2 threads, reported as items per second so that their ratio is read off one run.
#include <benchmark/benchmark.h>

#include <numeric>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/ensemble/roa.hpp"

namespace {

using namespace emff;

const ensemble::ClosedLoopCase& nominal() {
  static const ensemble::ClosedLoopCase c = ensemble::prepare_case(io::paper_scenario(), "reasonable");
  return c;
}

nlohmann::json sample(long index) {
  ensemble::MonteCarloSampleOptions options;
  options.seed = 1;
  return ensemble::run_montecarlo_sample(nominal().scenario, nominal(), index, options).record;
}

void BM_RoaPointTenHours(benchmark::State& state) {
  // The 10 % radial start, 10 h, the CLI's output grid, no linear response, no trajectory kept: one ROA point.
  const ensemble::RoaGrid grid =
      ensemble::roa_grid(nominal(), nominal().run_options(), "expansion_percent:10:20:2", "", {}, true);
  for (auto _ : state)
    benchmark::DoNotOptimize(ensemble::roa_point_record(nominal(), nominal().run_options(), grid, 0));
}
BENCHMARK(BM_RoaPointTenHours)->Unit(benchmark::kMillisecond);

void BM_MonteCarloSample(benchmark::State& state) {
  long index = 0;
  for (auto _ : state) benchmark::DoNotOptimize(sample(index++ % 16));
}
BENCHMARK(BM_MonteCarloSample)->Unit(benchmark::kMillisecond);

void BM_MonteCarloThroughput(benchmark::State& state) {
  std::vector<long> indices(64);  // enough that no single long sample decides the batch
  std::iota(indices.begin(), indices.end(), 0L);
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    ensemble::parallel_for(indices, threads, [](long i) { benchmark::DoNotOptimize(sample(i)); });
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(indices.size()));
}
BENCHMARK(BM_MonteCarloThroughput)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
