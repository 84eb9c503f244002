#include "engine/sim/conveyor_debris.h"

#include <cmath>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "engine/geometry/angles.h"

namespace binpick {
namespace {

// A point on the outline of part `k` (W), drawn uniformly by arc length, and the outward normal there.
void PointOnOutline(const std::vector<cv::Point2d>& outline_W, std::mt19937& rng, cv::Point2d* p_W,
                    cv::Point2d* n_W) {
  double length = 0;
  for (size_t i = 0; i < outline_W.size(); ++i) length += cv::norm(outline_W[(i + 1) % outline_W.size()] - outline_W[i]);
  double at = std::uniform_real_distribution<double>(0.0, length)(rng);
  double area2 = 0;  // orientation of the ring (counter-clockwise > 0)
  for (size_t i = 0; i < outline_W.size(); ++i) {
    const cv::Point2d& a = outline_W[i];
    const cv::Point2d& b = outline_W[(i + 1) % outline_W.size()];
    area2 += a.x * b.y - b.x * a.y;
  }
  for (size_t i = 0; i < outline_W.size(); ++i) {
    const cv::Point2d& a = outline_W[i];
    const cv::Point2d& b = outline_W[(i + 1) % outline_W.size()];
    const double len = cv::norm(b - a);
    if (at > len && i + 1 < outline_W.size()) { at -= len; continue; }
    const cv::Point2d d = (b - a) * (1.0 / std::max(len, 1e-12));
    *p_W = a + std::min(at, len) * d;
    *n_W = area2 > 0 ? cv::Point2d(d.y, -d.x) : cv::Point2d(-d.y, d.x);
    return;
  }
}

cv::Point2d RandomBeltPointW(const cv::Rect& belt, const cv::Matx33d& H_WI, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const cv::Point2d c_I(belt.x + uni(rng) * belt.width, belt.y + uni(rng) * belt.height);
  absl::StatusOr<cv::Point2d> c_W = ApplyHomography(H_WI, c_I);
  return c_W.ok() ? *c_W : cv::Point2d(0, 0);
}

std::vector<cv::Point2d> DiscW(const cv::Point2d& c_W, double r_m) {
  std::vector<cv::Point2d> disc;
  for (int k = 0; k < 12; ++k) disc.emplace_back(c_W.x + r_m * std::cos(k * kPi / 6), c_W.y + r_m * std::sin(k * kPi / 6));
  return disc;
}

// A thread from start_W heading along `heading` (radians): 3 segments turning by up to +-35 deg each, as quads.
std::vector<std::vector<cv::Point2d>> ThreadW(const cv::Point2d& start_W, double heading, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double length = 0.006 + 0.019 * uni(rng), half_width = 0.5 * (0.0004 + 0.0006 * uni(rng));
  std::vector<std::vector<cv::Point2d>> quads;
  cv::Point2d p = start_W;
  for (int k = 0; k < 3; ++k) {
    const cv::Point2d d(std::cos(heading), std::sin(heading)), n(-d.y, d.x);
    const cv::Point2d q = p + (length / 3) * d;
    quads.push_back({p - half_width * n, q - half_width * n, q + half_width * n, p + half_width * n});
    p = q;
    heading += (uni(rng) - 0.5) * 1.2;
  }
  return quads;
}

// Is p_W inside the outline (even-odd)?
bool Inside(const std::vector<cv::Point2d>& outline_W, const cv::Point2d& p) {
  std::vector<cv::Point2f> poly(outline_W.begin(), outline_W.end());
  return cv::pointPolygonTest(poly, cv::Point2f(p), false) > 0;
}

std::optional<DebrisPiece> ToImage(const std::vector<std::vector<cv::Point2d>>& polygons_W, const cv::Rect& belt,
                                   const cv::Matx33d& H_IW) {
  DebrisPiece piece;
  for (const auto& poly_W : polygons_W) {
    std::vector<cv::Point2d> poly_I;
    for (const cv::Point2d& p_W : poly_W) {
      absl::StatusOr<cv::Point2d> p_I = ApplyHomography(H_IW, p_W);
      if (!p_I.ok() || p_I->x < belt.x + 1 || p_I->y < belt.y + 1 || p_I->x > belt.br().x - 2 ||
          p_I->y > belt.br().y - 2) {
        return std::nullopt;
      }
      poly_I.push_back(*p_I);
    }
    piece.polygons_I.push_back(std::move(poly_I));
  }
  return piece;
}

}  // namespace

std::vector<DebrisPiece> MakeConveyorDebris(const std::vector<PlacedConveyorPart>& parts,
                                            const ConveyorDebrisParams& params, const cv::Rect& belt,
                                            const cv::Matx33d& H_WI, std::mt19937& rng) {
  const cv::Matx33d H_IW = H_WI.inv();
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<DebrisPiece> out;
  const auto add = [&](std::vector<std::vector<cv::Point2d>> polygons_W, bool dark, int part) {
    std::optional<DebrisPiece> piece = ToImage(polygons_W, belt, H_IW);
    if (!piece.has_value()) return;
    piece->dark = dark;
    piece->touches_part = part;
    out.push_back(std::move(*piece));
  };
  const int n_parts = static_cast<int>(parts.size());
  for (int i = 0; i < params.specks + params.threads; ++i) {
    const bool thread = i >= params.specks;
    const int part = (i % 2 == 0 && n_parts > 0) ? static_cast<int>(uni(rng) * n_parts) % n_parts : -1;
    cv::Point2d p_W, n_W(1, 0);
    if (part >= 0) {
      PointOnOutline(parts[part].truth.outline_W, rng, &p_W, &n_W);
    } else {
      p_W = RandomBeltPointW(belt, H_WI, rng);
    }
    const double r_m = 0.0006 + 0.0009 * uni(rng);
    const double heading = std::atan2(n_W.y, n_W.x) + (uni(rng) - 0.5) * 1.4;
    if (thread) {
      add(ThreadW(p_W - 0.0003 * n_W, heading, rng), false, part);
    } else {
      add({DiscW(p_W + 0.5 * r_m * n_W, r_m)}, false, part);
    }
  }
  for (int i = 0; i < params.dirt && n_parts > 0; ++i) {
    const int part = static_cast<int>(uni(rng) * n_parts) % n_parts;
    cv::Point2d p_W, n_W;
    PointOnOutline(parts[part].truth.outline_W, rng, &p_W, &n_W);
    const double r_m = 0.0006 + 0.0009 * uni(rng);
    const cv::Point2d c_W = p_W - (r_m + 0.002 + 0.006 * uni(rng)) * n_W;  // inside, clear of the edge
    if (Inside(parts[part].truth.outline_W, c_W)) add({DiscW(c_W, r_m)}, true, part);
  }
  return out;
}

}  // namespace binpick
