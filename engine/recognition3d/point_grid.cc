#include "engine/recognition3d/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/geometry/key_sort.h"

namespace binpick {
namespace {

uint64_t Mix(uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ULL;
  k ^= k >> 33;
  return k;
}

}  // namespace

PointGrid::PointGrid(const std::vector<Eigen::Vector3f>* points, float cell_m) : points_(points), cell_m_(cell_m) {
  if (points_ == nullptr || points_->empty() || !(cell_m_ > 0.0f)) {
    points_ = nullptr;
    return;
  }
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : *points_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  origin_ = lo;
  nx_ = static_cast<int>((hi.x() - lo.x()) / cell_m_) + 1;
  ny_ = static_cast<int>((hi.y() - lo.y()) / cell_m_) + 1;
  nz_ = static_cast<int>((hi.z() - lo.z()) / cell_m_) + 1;

  const int32_t n = static_cast<int32_t>(points_->size());
  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (int32_t i = 0; i < n; ++i) {
    int x, y, z;
    CellOf((*points_)[i], &x, &y, &z);
    keyed[i] = {static_cast<uint64_t>(CellKey(x, y, z)), static_cast<uint32_t>(i)};
  }
  SortByKey(&keyed);
  order_.resize(n);
  sorted_.resize(n);
  for (int32_t i = 0; i < n; ++i) {
    order_[i] = keyed[i].second;
    sorted_[i] = (*points_)[keyed[i].second];
  }

  const int64_t cells = static_cast<int64_t>(nx_) * ny_ * nz_;
  if (cells <= 4 * static_cast<int64_t>(n) + (int64_t{1} << 20)) {
    cell_start_.assign(cells + 1, 0);
    for (int32_t i = 0; i < n; ++i) ++cell_start_[keyed[i].first + 1];
    for (int64_t k = 0; k < cells; ++k) cell_start_[k + 1] += cell_start_[k];
    return;
  }
  int32_t num_cells = 0;
  for (int32_t i = 0; i < n; ++i) num_cells += (i == 0 || keyed[i].first != keyed[i - 1].first);
  uint64_t capacity = 16;
  while (capacity < 2ull * num_cells) capacity <<= 1;
  table_mask_ = capacity - 1;
  table_keys_.assign(capacity, -1);
  table_begin_.assign(capacity, 0);
  table_end_.assign(capacity, 0);
  for (int32_t i = 0; i < n;) {
    int32_t j = i;
    while (j < n && keyed[j].first == keyed[i].first) ++j;
    uint64_t slot = Mix(keyed[i].first) & table_mask_;
    while (table_keys_[slot] != -1) slot = (slot + 1) & table_mask_;
    table_keys_[slot] = static_cast<int64_t>(keyed[i].first);
    table_begin_[slot] = i;
    table_end_[slot] = j;
    i = j;
  }
}

int64_t PointGrid::CellKey(int x, int y, int z) const {
  return (static_cast<int64_t>(z) * ny_ + y) * nx_ + x;
}

void PointGrid::CellOf(const Eigen::Vector3f& p, int* x, int* y, int* z) const {
  *x = static_cast<int>(std::floor((p.x() - origin_.x()) / cell_m_));
  *y = static_cast<int>(std::floor((p.y() - origin_.y()) / cell_m_));
  *z = static_cast<int>(std::floor((p.z() - origin_.z()) / cell_m_));
}

void PointGrid::RowRange(int x0, int x1, int y, int z, int32_t* begin, int32_t* end) const {
  const int64_t key = CellKey(x0, y, z);
  if (!cell_start_.empty()) {
    *begin = cell_start_[key];
    *end = cell_start_[key + (x1 - x0) + 1];
    return;
  }
  *begin = *end = 0;
  uint64_t slot = Mix(static_cast<uint64_t>(key)) & table_mask_;
  while (table_keys_[slot] != -1) {
    if (table_keys_[slot] == key) {
      *begin = table_begin_[slot];
      *end = table_end_[slot];
      return;
    }
    slot = (slot + 1) & table_mask_;
  }
}

template <typename Visit>
void PointGrid::ForEachInCube(const Eigen::Vector3f& query, float r, Visit&& visit) const {
  int x0, y0, z0, x1, y1, z1;
  CellOf(query - Eigen::Vector3f::Constant(r), &x0, &y0, &z0);
  CellOf(query + Eigen::Vector3f::Constant(r), &x1, &y1, &z1);
  x0 = std::max(x0, 0), y0 = std::max(y0, 0), z0 = std::max(z0, 0);
  x1 = std::min(x1, nx_ - 1), y1 = std::min(y1, ny_ - 1), z1 = std::min(z1, nz_ - 1);
  const bool dense = !cell_start_.empty();
  for (int z = z0; z <= z1; ++z) {
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const int x_end = dense ? x1 : x;
        int32_t b, e;
        RowRange(x, x_end, y, z, &b, &e);
        for (int32_t k = b; k < e; ++k) visit(k);
        x = x_end;
      }
    }
  }
}

void PointGrid::RadiusSearch(const Eigen::Vector3f& query, float radius_m, std::vector<int32_t>* out) const {
  if (points_ == nullptr) return;
  const float r2 = radius_m * radius_m;
  ForEachInCube(query, radius_m, [&](int32_t k) {
    if ((sorted_[k] - query).squaredNorm() <= r2) out->push_back(order_[k]);
  });
}

int32_t PointGrid::Nearest(const Eigen::Vector3f& query, float max_dist_m, float* dist2) const {
  if (points_ == nullptr) return -1;
  float best = max_dist_m * max_dist_m;
  int32_t best_i = -1;
  ForEachInCube(query, max_dist_m, [&](int32_t k) {
    const int32_t i = order_[k];
    const float d2 = (sorted_[k] - query).squaredNorm();
    if (d2 <= best) {
      if (d2 < best || i < best_i) best_i = i;
      best = d2;
    }
  });
  if (best_i >= 0 && dist2 != nullptr) *dist2 = best;
  return best_i;
}

int64_t PointGrid::memory_bytes() const {
  return static_cast<int64_t>(table_keys_.capacity() * sizeof(int64_t) + sorted_.capacity() * sizeof(Eigen::Vector3f) +
                              (table_begin_.capacity() + table_end_.capacity() + order_.capacity() +
                               cell_start_.capacity()) * sizeof(int32_t));
}

}  // namespace binpick
