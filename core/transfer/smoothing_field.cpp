#include "transfer/smoothing_field.h"

#include <algorithm>
#include <map>

#include "transfer/harmonic.h"

namespace lanteri {

SmoothingField::SmoothingField(const MatrixX3d& V, const MatrixX3i& F,
                               const SurfaceTopology& /*topo*/, const RegionGraph& graph,
                               const ProgressStage& progress)
    : K_(graph.region_count) {
  const int nV = int(V.rows());
  const int D = K_ + 1;  // domain K is the outside faces
  auto domain_of_side = [&](int side) { return side == kOutside ? K_ : side; };
  std::map<std::pair<int, int>, int> index;
  // Per vertex: the borders it lies on (for the Dirichlet value) per domain.
  std::vector<std::vector<int>> vertex_borders(static_cast<size_t>(nV));
  for (const auto& b : graph.borders) {
    if (b.other == kOpenBoundary) continue;
    auto [it, inserted] = index.emplace(std::make_pair(b.region, b.other), int(borders_.size()));
    if (inserted) {
      borders_.push_back({b.region, b.other});
      border_domains_.push_back({domain_of_side(b.region), domain_of_side(b.other)});
    }
    for (int v : b.vertices) {
      auto& list = vertex_borders[size_t(v)];
      if (std::find(list.begin(), list.end(), it->second) == list.end()) list.push_back(it->second);
    }
  }
  border_dirichlet_.resize(borders_.size());
  std::vector<int> dirichlet_id(size_t(nV), -1);
  for (int v = 0; v < nV; ++v)
    if (!vertex_borders[size_t(v)].empty()) {
      dirichlet_id[size_t(v)] = int(dirichlet_vertex_.size());
      for (int b : vertex_borders[size_t(v)])
        border_dirichlet_[size_t(b)].push_back(int(dirichlet_vertex_.size()));
      dirichlet_vertex_.push_back(v);
      dirichlet_borders_.push_back(vertex_borders[size_t(v)]);
    }

  // Faces per domain.
  std::vector<std::vector<int>> domain_faces(static_cast<size_t>(D));
  for (int f = 0; f < int(F.rows()); ++f) {
    const int l = graph.labels[size_t(f)];
    domain_faces[size_t(l < 0 ? K_ : l)].push_back(f);
  }
  domains_.resize(size_t(D));
  std::vector<int> local(size_t(nV), -1);
  ParallelProgress steps(progress, D);
#pragma omp parallel for schedule(dynamic, 1) firstprivate(local)
  for (int d = 0; d < D; ++d) {
    Domain& dom = domains_[size_t(d)];
    const auto& faces = domain_faces[size_t(d)];
    if (!steps.step() || faces.empty()) continue;
    for (size_t b = 0; b < borders_.size(); ++b)
      if (border_domains_[b][0] == d || border_domains_[b][1] == d)
        dom.border_ids.push_back(int(b));
    // Interior = domain vertices not on one of this domain's borders.
    std::vector<int> boundary_local;  // dirichlet vertices of this domain
    std::vector<int> verts;
    for (int f : faces)
      for (int k = 0; k < 3; ++k) verts.push_back(F(f, k));
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    auto on_own_border = [&](int v) {
      const int id = dirichlet_id[size_t(v)];
      if (id < 0) return false;
      for (int b : dirichlet_borders_[size_t(id)])
        if (border_domains_[size_t(b)][0] == d || border_domains_[size_t(b)][1] == d) return true;
      return false;
    };
    for (int v : verts) {
      if (on_own_border(v)) {
        local[size_t(v)] = -2 - int(boundary_local.size());
        boundary_local.push_back(v);
      } else {
        local[size_t(v)] = int(dom.interior.size());
        dom.interior.push_back(v);
      }
    }
    const int n = int(dom.interior.size());
    const int nb = int(dom.border_ids.size());
    if (n == 0 || nb == 0) {
      dom.phi.resize(n, nb);
      dom.phi.setZero();
      for (int v : verts) local[size_t(v)] = -1;
      continue;
    }
    // Dirichlet value of a boundary vertex for border column c: its share among the domain's
    // own borders it lies on.
    auto boundary_values = [&](int v, Eigen::Ref<Eigen::RowVectorXd> row) {
      const int id = dirichlet_id[size_t(v)];
      row.setZero();
      int own = 0;
      for (int b : dirichlet_borders_[size_t(id)])
        if (border_domains_[size_t(b)][0] == d || border_domains_[size_t(b)][1] == d) {
          ++own;
          for (int c = 0; c < nb; ++c) row[c] += b == dom.border_ids[size_t(c)];
        }
      if (own) row /= double(own);
    };
    Eigen::MatrixXd phi = harmonic_extension(V, F, faces, local, n, nb, boundary_values);
    phi = phi.unaryExpr([](double x) { return std::clamp(x, 0.0, 1.0); });
    dom.phi = (phi * 65535.0).array().round().cast<uint16_t>().matrix();
    for (int v : verts) local[size_t(v)] = -1;
  }
  steps.finish();
}

int SmoothingField::border_index(int region, int other) const {
  for (size_t b = 0; b < borders_.size(); ++b)
    if ((borders_[b].region == region && borders_[b].other == other) ||
        (borders_[b].region == other && borders_[b].other == region))
      return int(b);
  return -1;
}

void SmoothingField::evaluate_domain(int d, const std::vector<double>& values,
                                     std::vector<float>& field) const {
  const Domain& dom = domains_[size_t(d)];
  const int nb = int(dom.border_ids.size());
  if (nb == 0) return;
  Eigen::VectorXf s(nb);
  for (int c = 0; c < nb; ++c) s[c] = float(values[size_t(dom.border_ids[size_t(c)])]);
  // Harmonic weights sum to 1 where the domain is connected to its borders; renormalize so a
  // constant value stays exactly constant.
  for (size_t i = 0; i < dom.interior.size(); ++i) {
    const uint16_t* row = dom.phi.data() + i * size_t(nb);
    float total = 0, dot = 0;
    for (int c = 0; c < nb; ++c) {
      total += float(row[c]);
      dot += float(row[c]) * s[c];
    }
    field[size_t(dom.interior[i])] = total > 0.5f ? dot / total : s.mean();
  }
}

void SmoothingField::set_all(const std::vector<double>& values, std::vector<float>& field) const {
  for (size_t i = 0; i < dirichlet_vertex_.size(); ++i) {
    double sum = 0;
    for (int b : dirichlet_borders_[i]) sum += values[size_t(b)];
    field[size_t(dirichlet_vertex_[i])] = float(sum / double(dirichlet_borders_[i].size()));
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int d = 0; d < int(domains_.size()); ++d) evaluate_domain(d, values, field);
}

std::vector<int> SmoothingField::update_border(int b, const std::vector<double>& values,
                                               std::vector<float>& field,
                                               int* domains_touched) const {
  std::vector<int> changed;
  for (int i : border_dirichlet_[size_t(b)]) {
    double sum = 0;
    for (int c : dirichlet_borders_[size_t(i)]) sum += values[size_t(c)];
    field[size_t(dirichlet_vertex_[size_t(i)])] =
        float(sum / double(dirichlet_borders_[size_t(i)].size()));
    changed.push_back(dirichlet_vertex_[size_t(i)]);
  }
  int touched = 0;
  for (int d : border_domains_[size_t(b)]) {
    if (d < 0 || d >= int(domains_.size())) continue;
    ++touched;
    evaluate_domain(d, values, field);
    changed.insert(changed.end(), domains_[size_t(d)].interior.begin(),
                   domains_[size_t(d)].interior.end());
  }
  if (domains_touched) *domains_touched = touched;
  return changed;
}

size_t SmoothingField::bytes() const {
  size_t b = 0;
  for (const auto& d : domains_)
    b += d.interior.size() * 4 + size_t(d.phi.size()) * 2 + d.border_ids.size() * 4;
  b += dirichlet_vertex_.size() * 4;
  for (const auto& l : dirichlet_borders_) b += l.size() * 4 + 24;
  for (const auto& l : border_dirichlet_) b += l.size() * 4 + 24;
  return b;
}

}  // namespace lanteri
