// The per-task cost of the ensembles (docs/ensembles.md): one ROA point (a 10 h nominal run, record only), one Monte
// Carlo sample of the paper's default dispersions (re-parse, trim, design and run), and the throughput of a batch
// of samples on 1 and 2 threads, reported as items per second so that their ratio is read off one run.
#include <benchmark/benchmark.h>

#include <numeric>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/parallel_for.hpp"

namespace {

using namespace emff;

const ensemble::ClosedLoopCase& nominal() {
  static const ensemble::ClosedLoopCase c = ensemble::prepare_case(io::paper_scenario(), "reasonable");
  return c;
}

nlohmann::json sample(long index) {
  const io::Scenario& paper = nominal().scenario;
  const io::Scenario s = io::reparse_scenario(paper, ensemble::sample_overrides(paper.montecarlo, 1, index));
  sim::SimulationOptions options = s.simulation;
  options.initial = s.initial_deviation.value_or(sim::InitialDeviation{});
  options.perturbation.seed = ensemble::sample_perturbation_seed(1, index);
  return ensemble::run_record(ensemble::prepare_case(s, "reasonable"), options);
}

void BM_RoaPointTenHours(benchmark::State& state) {
  // The 10 % radial start, 10 h, the CLI's output grid, no linear response, no trajectory kept: one ROA point.
  sim::SimulationOptions options = nominal().scenario.simulation;
  options.initial = sim::InitialDeviation::radial(0.10 * 7.5);
  for (auto _ : state) benchmark::DoNotOptimize(ensemble::run_record(nominal(), options));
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
