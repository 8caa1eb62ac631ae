// libFuzzer target for the core API: a small random mesh, labels, landmarks and parameters
// decoded from the input, through segment (VSA), abstract and stylize. Any InputError is a clean
// refusal, and so is a set-up cancelled from its progress callback (at a point the input picks);
// a crash, a sanitizer report or a non-finite result from finite input is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "abstraction/abstraction.h"
#include "mesh/mesh.h"
#include "regions/vsa.h"
#include "stylizer.h"

namespace {

// Reads bytes one at a time; past the end it yields zeros.
struct Bytes {
  const uint8_t* data;
  size_t size, at = 0;
  uint8_t next() { return at < size ? data[at++] : 0; }
  double unit() { return next() / 255.0; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lanteri;
  Bytes in{data, size};
  const int nV = 3 + in.next() % 40, nF = 1 + in.next() % 64;
  MatrixX3d V(nV, 3);
  const double scale = std::pow(10.0, double(int(in.next() % 13) - 6));  // 1e-6 .. 1e6
  for (int i = 0; i < nV; ++i)
    for (int k = 0; k < 3; ++k) V(i, k) = (int(in.next()) - 128) * scale / 16;
  MatrixX3i F(nF, 3);
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) F(f, k) = in.next() % nV;
  const int K = 1 + in.next() % 8;
  std::vector<int> labels(static_cast<size_t>(nF));
  for (auto& l : labels) l = int(in.next() % (K + 1)) - 1;
  try {
    check_arrays(V, F);
    SurfaceTopology topo(F, nV);
    analyze_mesh(V, F, topo);
    VsaOptions vsa;
    vsa.regions = 1 + in.next() % 6;
    vsa.seed = in.next();
    vsa.max_iterations = 1 + in.next() % 4;
    try {
      const VsaResult r = segment_vsa(V, F, topo, vsa);
      build_abstraction(V, F, topo, r.labels);
    } catch (const InputError&) {
    }
    AbstractionOptions abstraction;
    abstraction.chord_tolerance = in.unit() * 2;
    build_abstraction(V, F, topo, labels, abstraction);

    std::map<std::string, Landmark> landmarks;
    const auto& names = landmark_names();
    for (int i = in.next() % 5; i > 0; --i) {
      const std::string& name = names[in.next() % names.size()];
      landmarks[name] = Landmark{name, int(in.next() % nV), -1, Vec3::Zero()};
    }
    // Some set-ups are cancelled at their n-th progress report (n = 1..15; 0: never).
    const int stop_at = in.next() % 16;
    int reports = 0;
    const Progress progress = [&](double fraction, const std::string&) {
      if (!(fraction >= 0 && fraction <= 1)) __builtin_trap();
      return stop_at == 0 || ++reports < stop_at;
    };
    std::unique_ptr<Stylizer> made;
    try {
      made = std::make_unique<Stylizer>(V, F, labels, landmarks, abstraction, PyramidOptions{},
                                        progress);
    } catch (const Cancelled&) {
      return 0;
    }
    Stylizer& s = *made;
    StyleParams p;
    p.coarse.exaggeration = in.unit() * 2.9;
    p.planarize = in.unit();
    p.smoothing = in.unit() * 2;
    p.coarse.lanteri = in.next() % 2;
    s.set_params(p);
    const MatrixX3f& out = s.update();
    if (!out.allFinite()) __builtin_trap();
    s.measure_changes(out.cast<double>());
  } catch (const InputError&) {
  }
  return 0;
}
