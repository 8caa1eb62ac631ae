// Micro-benchmarks of the interactive loop on the built-in bust (no ../shared needed):
//   build/bench/bench_update --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   LANTERI_BENCH_SUBDIVISIONS=7 build/bench/bench_update   the bust at 149k vertices (6: 36k)
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>

#include "mesh/builtin.h"
#include "regions/vsa.h"
#include "stylizer.h"

namespace {

using namespace lanteri;

int subdivisions() {
  const char* text = std::getenv("LANTERI_BENCH_SUBDIVISIONS");
  return text ? std::atoi(text) : 6;
}

struct Fixture {
  BuiltinHead head = builtin_head(subdivisions());
  std::vector<int> labels;
  std::map<std::string, Landmark> landmarks;
  Fixture() {
    SurfaceTopology topo(head.F, int(head.V.rows()));
    labels = segment_vsa(head.V, head.F, topo, VsaOptions{}).labels;
    for (const auto& [name, v] : head.landmarks)
      landmarks[name] = Landmark{name, v, -1, Vec3::Zero()};
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// An update that re-runs the coarse solve (lambda_d changes every time); with the argument 1, as
// a drag makes it (update(interactive): the solve capped at a few steps).
void BM_UpdateWithSolve(benchmark::State& state) {
  const Fixture& f = fixture();
  Stylizer s(f.head.V, f.head.F, f.labels, f.landmarks);
  StyleParams p;
  s.update();
  const bool interactive = state.range(0) != 0;
  int i = 0;
  for (auto _ : state) {
    p.coarse.exaggeration = 1.0 + 0.2 * std::sin(double(i++));
    s.set_params(p);
    benchmark::DoNotOptimize(s.update(interactive).data());
  }
  state.counters["vertices"] = double(f.head.V.rows());
}
BENCHMARK(BM_UpdateWithSolve)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// A transfer-only update (planarization): region transforms and the blend.
void BM_UpdatePlanarize(benchmark::State& state) {
  const Fixture& f = fixture();
  Stylizer s(f.head.V, f.head.F, f.labels, f.landmarks);
  StyleParams p;
  s.update();
  int i = 0;
  for (auto _ : state) {
    p.planarize = 0.1 + 0.01 * (i++ % 50);
    s.set_params(p);
    benchmark::DoNotOptimize(s.update().data());
  }
}
BENCHMARK(BM_UpdatePlanarize)->Unit(benchmark::kMillisecond);

void BM_Setup(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    Stylizer s(f.head.V, f.head.F, f.labels, f.landmarks);
    benchmark::DoNotOptimize(&s);
  }
}
BENCHMARK(BM_Setup)->Unit(benchmark::kMillisecond);

void BM_Vsa(benchmark::State& state) {
  const Fixture& f = fixture();
  SurfaceTopology topo(f.head.F, int(f.head.V.rows()));
  for (auto _ : state)
    benchmark::DoNotOptimize(segment_vsa(f.head.V, f.head.F, topo, VsaOptions{}));
}
BENCHMARK(BM_Vsa)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
