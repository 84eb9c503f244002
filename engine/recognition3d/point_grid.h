#pragma once
// PointGrid: a uniform hash grid over a fixed set of 3D points (metres, any one frame) for radius and
// nearest-neighbour queries. Written by hand because PPF voting asks for one radius query per reference point and
// ICP for one nearest neighbour per model point and iteration: a grid with cells of the query radius answers both
// with a 27-cell scan and no allocation, and keeps PCL out of the recognition headers. Cells are indexed densely
// (CSR over all cells, so a row of cells along x is one contiguous run of points) when the grid has at most
// 4 cells per point plus 2^20; sparse grids (a few outliers far away) fall back to an open-addressing hash of the
// occupied cells. Points are copied in cell order, so a scan reads memory sequentially.
// Ownership: keeps a pointer to the caller's point vector, which must outlive the grid and not change.
// Thread-safety: immutable after construction; const methods may be called concurrently.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace binpick {

class PointGrid {
 public:
  PointGrid() = default;
  // Indexes `points` (not copied) with cubic cells of edge `cell_m` (> 0).
  PointGrid(const std::vector<Eigen::Vector3f>* points, float cell_m);

  // Appends to `out` the indices of points within `radius_m` (<= cell edge gives a 27-cell scan; larger radii
  // scan more cells) of `query`. Order: by cell, then by index (deterministic).
  void RadiusSearch(const Eigen::Vector3f& query, float radius_m, std::vector<int32_t>* out) const;
  // Index of the nearest point within `max_dist_m` of `query`, or -1. Squared distance in `dist2` when found.
  int32_t Nearest(const Eigen::Vector3f& query, float max_dist_m, float* dist2 = nullptr) const;

  float cell_m() const { return cell_m_; }
  size_t size() const { return points_ == nullptr ? 0 : points_->size(); }
  int64_t memory_bytes() const;

 private:
  int64_t CellKey(int x, int y, int z) const;
  void CellOf(const Eigen::Vector3f& p, int* x, int* y, int* z) const;
  // Range [begin, end) in order_ of the points in cells (x0..x1, y, z), x0 <= x1 inside the grid; empty cells give
  // begin == end. Dense: one run; hashed: call once per cell (x0 == x1).
  void RowRange(int x0, int x1, int y, int z, int32_t* begin, int32_t* end) const;
  // Calls visit(k) for every position k in order_ / sorted_ in the cells overlapping the cube of half-size r
  // around query.
  template <typename Visit>
  void ForEachInCube(const Eigen::Vector3f& query, float r, Visit&& visit) const;

  const std::vector<Eigen::Vector3f>* points_ = nullptr;
  float cell_m_ = 1.0f;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int32_t> order_;            // point indices sorted by cell key (stable: by index within a cell)
  std::vector<Eigen::Vector3f> sorted_;   // the points in that order
  // Dense index: cell key k holds order_[cell_start_[k], cell_start_[k + 1]); empty when hashed.
  std::vector<int32_t> cell_start_;
  // Hashed index: open-addressing table from occupied cell key to its run in order_.
  std::vector<int64_t> table_keys_;
  std::vector<int32_t> table_begin_;
  std::vector<int32_t> table_end_;
  uint64_t table_mask_ = 0;
};

}  // namespace binpick
