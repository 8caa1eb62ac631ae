#include "transfer/anchor_correction.h"

#include <algorithm>
#include <array>
#include <map>
#include <unordered_map>

#include "transfer/harmonic.h"

namespace lanteri {
namespace {

// Per border vertex, its anchors' weights: linear in arc length between consecutive anchors of
// each polyline it lies on (averaged over polylines; an anchor itself gets weight 1).
std::vector<std::map<int, double>> hat_weights(const MatrixX3d& V, const Abstraction& abs) {
  std::unordered_map<int, int> anchor_of;
  for (size_t a = 0; a < abs.anchor_vertex.size(); ++a) anchor_of[abs.anchor_vertex[a]] = int(a);
  std::vector<std::map<int, double>> w(size_t(V.rows()));
  std::vector<int> uses(size_t(V.rows()), 0);
  auto add = [&](int v, int a0, int a1, double t) {
    w[size_t(v)][a0] += 1.0 - t;
    w[size_t(v)][a1] += t;
    ++uses[size_t(v)];
  };
  for (size_t bi = 0; bi < abs.graph.borders.size(); ++bi) {
    const auto& b = abs.graph.borders[bi];
    const auto& pos = abs.border_anchor_index[bi];
    if (pos.empty()) continue;
    std::vector<double> s(b.vertices.size(), 0.0);  // arc length along the polyline
    for (size_t i = 1; i < s.size(); ++i)
      s[i] = s[i - 1] + (V.row(b.vertices[i]) - V.row(b.vertices[i - 1])).norm();
    if (pos.size() == 1) {
      const int a = anchor_of.at(b.vertices[size_t(pos[0])]);
      for (int v : b.vertices) add(v, a, a, 0.0);
      continue;
    }
    for (size_t k = 0; k + 1 < pos.size(); ++k) {
      const int a0 = anchor_of.at(b.vertices[size_t(pos[k])]);
      const int a1 = anchor_of.at(b.vertices[size_t(pos[k + 1])]);
      const double len = s[size_t(pos[k + 1])] - s[size_t(pos[k])];
      for (int i = pos[k] + 1; i < pos[k + 1]; ++i)
        add(b.vertices[size_t(i)], a0, a1, len > 0 ? (s[size_t(i)] - s[size_t(pos[k])]) / len : 0);
    }
  }
  for (size_t v = 0; v < w.size(); ++v)
    for (auto& [a, x] : w[v]) x /= double(uses[v]);
  for (size_t a = 0; a < abs.anchor_vertex.size(); ++a)  // an anchor follows itself alone
    w[size_t(abs.anchor_vertex[a])] = {{int(a), 1.0}};
  return w;
}

}  // namespace

// The kTerms largest weights of each row of phi, less the next largest, renormalized and
// quantized. Subtracting the first weight left out keeps the field continuous: where another
// anchor overtakes the kTerms-th, both weigh zero, so the switch makes no step (a plain cut
// left creases across the regions, visible in the shading). Anchors and border vertices have at
// most two weights, so they keep theirs exactly.
std::vector<AnchorCorrection::Row> AnchorCorrection::sparse_rows(const Eigen::MatrixXd& phi,
                                                                 int region) {
  std::vector<Row> out(size_t(phi.rows()));
  std::vector<std::pair<double, int>> order;
  for (Eigen::Index i = 0; i < phi.rows(); ++i) {
    order.clear();
    for (Eigen::Index a = 0; a < phi.cols(); ++a)
      if (phi(i, a) > 0) order.push_back({-std::min(phi(i, a), 1.0), int(a)});
    const size_t kept = std::min<size_t>(order.size(), kTerms);
    const size_t sorted = std::min<size_t>(order.size(), kTerms + 1);
    std::partial_sort(order.begin(), order.begin() + long(sorted), order.end());
    double floor = sorted > kept ? -order[kept].first : 0.0;
    double total = 0;
    for (size_t k = 0; k < kept; ++k) total += -order[k].first - floor;
    if (!(total > 0)) {  // five equal weights: nothing to tell them apart, keep the plain four
      floor = 0;
      for (size_t k = 0; k < kept; ++k) total += -order[k].first;
    }
    Entry& e = out[size_t(i)].entry;
    e.region = uint16_t(region);
    for (int k = 0; k < kTerms; ++k) e.anchor[k] = kNoAnchor;
    for (int k = 0; k + 1 < kTerms; ++k) e.weight[k] = 0;
    if (!(total > 0)) continue;
    // Quantized so that they sum to 65535 exactly (the rounding goes to the largest): the last
    // kept anchor's weight is then what the others leave.
    long sum = 0;
    std::array<long, kTerms> q{};
    for (size_t k = 0; k < kept; ++k) {
      q[k] = std::lround((-order[k].first - floor) / total * 65535.0);
      sum += q[k];
    }
    q[0] += 65535 - sum;
    for (size_t k = 0; k < kept; ++k) {
      e.anchor[k] = uint16_t(order[k].second);
      if (k + 1 < size_t(kTerms)) e.weight[k] = uint16_t(q[k]);
    }
  }
  return out;
}

AnchorCorrection::AnchorCorrection(const MatrixX3d& V, const MatrixX3i& F,
                                   const SurfaceTopology& topo, const Abstraction& abs,
                                   const SkinningPyramid& pyramid, const ProgressStage& progress) {
  const int K = abs.graph.region_count;
  const int nV = int(V.rows());
  const auto hats = hat_weights(V, abs);
  // Each region's band: its own vertices and those its widest skinning weights reach; and where
  // the borders hold its correction: its own vertices and those it weighs kHoldWeight at.
  std::vector<std::vector<int>> band(static_cast<size_t>(K)), held(static_cast<size_t>(K));
  const SparseWeights& top = pyramid.level(pyramid.levels() - 1);
  for (int v = 0; v < nV; ++v)
    for (uint32_t i = top.offsets[size_t(v)]; i < top.offsets[size_t(v) + 1]; ++i) {
      if (top.region[i] >= K) continue;
      if (top.weight_of(i) >= kBandWeight) band[top.region[i]].push_back(v);
      if (top.weight_of(i) >= kHoldWeight) held[top.region[i]].push_back(v);
    }
  for (int f = 0; f < int(F.rows()); ++f) {
    const int l = abs.graph.labels[size_t(f)];
    if (l >= 0)
      for (int k = 0; k < 3; ++k)
        band[size_t(l)].push_back(F(f, k)), held[size_t(l)].push_back(F(f, k));
  }
  std::vector<std::vector<Row>> rows(static_cast<size_t>(K));
  anchors_.assign(size_t(K), {});
  std::vector<int> local(size_t(nV), -1);
  std::vector<char> in_band(size_t(nV), 0);
  ParallelProgress steps(progress, K);
#pragma omp parallel for schedule(dynamic, 1) firstprivate(local, in_band)
  for (int r = 0; r < K; ++r) {
    if (!steps.step()) continue;
    auto& verts = band[size_t(r)];
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    auto& holds = held[size_t(r)];
    std::sort(holds.begin(), holds.end());
    holds.erase(std::unique(holds.begin(), holds.end()), holds.end());
    auto& anchors = anchors_[size_t(r)];
    anchors = abs.region_anchors[size_t(r)];
    if (anchors.empty()) continue;  // a closed region on its own: nothing to correct
    // The border vertices the region is held at are fixed (Dirichlet); the anchors of other
    // regions' borders join the region's own, in the order the band meets them.
    std::map<int, int> column;
    for (size_t c = 0; c < anchors.size(); ++c) column[anchors[c]] = int(c);
    std::vector<char> fixed(verts.size(), 0);
    for (size_t i = 0; i < verts.size(); ++i) {
      const int v = verts[i];
      in_band[size_t(v)] = 1;
      fixed[i] = !hats[size_t(v)].empty() && std::binary_search(holds.begin(), holds.end(), v);
      if (fixed[i])
        for (const auto& [a, x] : hats[size_t(v)])
          if (column.emplace(a, int(anchors.size())).second) anchors.push_back(a);
    }
    std::vector<int> faces;
    for (int v : verts)
      for (int j = topo.vertex_face_offsets[size_t(v)]; j < topo.vertex_face_offsets[size_t(v) + 1];
           ++j) {
        const int f = topo.vertex_faces[size_t(j)];
        if (in_band[size_t(F(f, 0))] && in_band[size_t(F(f, 1))] && in_band[size_t(F(f, 2))])
          faces.push_back(f);
      }
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    int interior = 0;
    for (size_t i = 0; i < verts.size(); ++i) local[size_t(verts[i])] = fixed[i] ? -2 : interior++;
    auto boundary = [&](int v, Eigen::Ref<Eigen::RowVectorXd> row) {
      row.setZero();
      for (const auto& [a, x] : hats[size_t(v)]) {
        auto it = column.find(a);
        if (it != column.end()) row[it->second] += x;
      }
    };
    const int na = int(anchors.size());
    const Eigen::MatrixXd solved = harmonic_extension(V, F, faces, local, interior, na, boundary);
    Eigen::MatrixXd phi(Eigen::Index(verts.size()), na);
    Eigen::RowVectorXd row(na);
    for (size_t i = 0; i < verts.size(); ++i) {
      if (fixed[i]) {
        boundary(verts[i], row);
        phi.row(Eigen::Index(i)) = row;
      } else {
        phi.row(Eigen::Index(i)) = solved.row(local[size_t(verts[i])]);
      }
    }
    rows[size_t(r)] = sparse_rows(phi, r);
    for (size_t i = 0; i < rows[size_t(r)].size(); ++i) rows[size_t(r)][i].vertex = verts[i];
    for (int v : verts) local[size_t(v)] = -1, in_band[size_t(v)] = 0;
  }
  steps.finish();
  // Per vertex, its regions' entries.
  offsets_.assign(size_t(nV) + 1, 0);
  for (int r = 0; r < K; ++r)
    for (const auto& row : rows[size_t(r)]) ++offsets_[size_t(row.vertex) + 1];
  for (int v = 0; v < nV; ++v) offsets_[size_t(v) + 1] += offsets_[size_t(v)];
  entries_.resize(offsets_.back());
  std::vector<uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (int r = 0; r < K; ++r)
    for (const auto& row : rows[size_t(r)]) entries_[fill[size_t(row.vertex)]++] = row.entry;
}

std::vector<double> AnchorCorrection::weights(int v, int r) const {
  const int anchors = int(anchors_[size_t(r)].size());
  std::vector<double> w;
  for (uint32_t i = offsets_[size_t(v)]; i < offsets_[size_t(v) + 1]; ++i) {
    const Entry& e = entries_[i];
    if (e.region != r) continue;
    w.assign(size_t(anchors), 0.0);
    e.for_each([&](int anchor, uint32_t weight) {
      if (anchor < anchors) w[size_t(anchor)] += weight / 65535.0;
    });
  }
  return w;
}

size_t AnchorCorrection::bytes() const {
  size_t lists = 0;
  for (const auto& a : anchors_) lists += a.size() * sizeof(int);
  return offsets_.size() * 4 + entries_.size() * sizeof(Entry) + lists;
}

}  // namespace lanteri
