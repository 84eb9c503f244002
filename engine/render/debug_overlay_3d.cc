#include "engine/render/debug_overlay_3d.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <array>
#include <map>
#include <optional>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace binpick {
namespace {

const cv::Scalar kGrasp(255, 255, 255);      // BGR
const cv::Scalar kRejected(175, 175, 175);
const cv::Scalar kShadow(0, 0, 0);
constexpr double kDim = 0.72;                // the depth colours are dimmed so the drawing stands out

bool Finite(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

cv::Point Px(const Eigen::Vector2d& p) { return cv::Point(cvRound(p.x()), cvRound(p.y())); }

bool Sane(const Eigen::Vector2d& p) { return std::abs(p.x()) < 1e5 && std::abs(p.y()) < 1e5; }

void Text(cv::Mat& img, const std::string& text, cv::Point at, const cv::Scalar& colour, double scale,
          int thickness = 1) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, kShadow, thickness + 2, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

// Filled silhouette of mesh_A posed at X_SA, as the outer contours in the picture.
std::vector<std::vector<cv::Point>> SilhouetteContours(const TriangleMesh& mesh_A, const Eigen::Isometry3d& X_SA,
                                                       const DebugView3d& view) {
  constexpr int kShift = 3;
  cv::Mat mask = cv::Mat::zeros(view.height_px, view.width_px, CV_8UC1);
  std::vector<Eigen::Vector2d> uv(mesh_A.vertices.size());
  std::vector<char> ok(mesh_A.vertices.size());
  for (size_t i = 0; i < mesh_A.vertices.size(); ++i) {
    const Eigen::Vector3d p_S = X_SA * mesh_A.vertices[i];
    ok[i] = view.Visible(p_S);
    if (ok[i]) {
      uv[i] = view.Project(p_S);
      ok[i] = Sane(uv[i]);
    }
  }
  cv::Point tri[3];
  for (const auto& t : mesh_A.triangles) {
    if (!ok[t[0]] || !ok[t[1]] || !ok[t[2]]) continue;
    for (int k = 0; k < 3; ++k) {
      tri[k] = cv::Point(cvRound(uv[t[k]].x() * (1 << kShift)), cvRound(uv[t[k]].y() * (1 << kShift)));
    }
    cv::fillConvexPoly(mask, tri, 3, cv::Scalar(255), cv::LINE_8, kShift);
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  return contours;
}

void Outline(cv::Mat& canvas, const std::vector<std::vector<cv::Point>>& contours, const cv::Scalar& colour,
             int thickness) {
  cv::polylines(canvas, contours, true, kShadow, thickness + 2, cv::LINE_AA);
  cv::polylines(canvas, contours, true, colour, thickness, cv::LINE_AA);
}

// Depth (Z in S) per picture pixel, 0 = nothing seen there.
cv::Mat DepthPicture(const PointCloud& cloud_S, const DebugView3d& view) {
  cv::Mat z(view.height_px, view.width_px, CV_32FC1, cv::Scalar(0));
  const bool grid = cloud_S.organized() && view.kind == DebugView3d::Kind::kPinhole &&
                    cloud_S.width == view.grid_width_px && cloud_S.height == view.grid_height_px;
  if (grid) {
    // Each picture pixel shows the grid pixel under its centre (nearest neighbour when zoomed in).
    for (int v = 0; v < view.height_px; ++v) {
      const int v_grid = static_cast<int>(std::floor(view.grid_v0_px + (v + 0.5) / view.grid_zoom));
      if (v_grid < 0 || v_grid >= cloud_S.height) continue;
      float* row = z.ptr<float>(v);
      for (int u = 0; u < view.width_px; ++u) {
        const int u_grid = static_cast<int>(std::floor(view.grid_u0_px + (u + 0.5) / view.grid_zoom));
        if (u_grid < 0 || u_grid >= cloud_S.width) continue;
        const Eigen::Vector3f& p = cloud_S.points[static_cast<size_t>(v_grid) * cloud_S.width + u_grid];
        if (Finite(p) && p.z() > 0) row[u] = p.z();
      }
    }
    return z;
  }
  // Splat every point (nearest wins); the splat radius follows the point spacing in the picture.
  int radius = std::clamp(static_cast<int>(std::floor(0.5 * view.grid_zoom)), 0, 4);
  if (view.kind == DebugView3d::Kind::kOrthographicTop && !cloud_S.empty()) {
    const double spacing_px =
        std::sqrt(static_cast<double>(view.width_px) * view.height_px / static_cast<double>(cloud_S.size()));
    radius = std::max(radius, std::clamp(static_cast<int>(std::ceil(0.5 * spacing_px)), 0, 4));
  }
  for (const Eigen::Vector3f& p : cloud_S.points) {
    if (!Finite(p)) continue;
    const Eigen::Vector3d p_S = p.cast<double>();
    if (!view.Visible(p_S)) continue;
    const Eigen::Vector2d uv = view.Project(p_S);
    const int u0 = static_cast<int>(std::floor(uv.x())), v0 = static_cast<int>(std::floor(uv.y()));
    for (int v = v0 - radius; v <= v0 + radius; ++v) {
      if (v < 0 || v >= view.height_px) continue;
      float* row = z.ptr<float>(v);
      for (int u = u0 - radius; u <= u0 + radius; ++u) {
        if (u < 0 || u >= view.width_px) continue;
        if (row[u] == 0 || p.z() < row[u]) row[u] = p.z();
      }
    }
  }
  return z;
}

int TurboOrJet() {
#ifdef CV_VERSION_MAJOR
#if CV_VERSION_MAJOR > 4 || (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR >= 2)
  return cv::COLORMAP_TURBO;
#else
  return cv::COLORMAP_JET;
#endif
#else
  return cv::COLORMAP_JET;
#endif
}

// The depth picture of cloud_S colour-mapped, linear between the 1st and 99th percentile of the seen depths
// (near = red, far = blue), dimmed; black where nothing is seen. Sets *z_near and *z_far (metres) to that range.
cv::Mat DepthColourCanvas(const PointCloud& cloud_S, const DebugView3d& view, double* z_near_out, double* z_far_out) {
  // Tried: a rank (histogram-equalised) map; it spreads the sensor noise of a flat bin floor over every colour.
  const cv::Mat z = DepthPicture(cloud_S, view);
  std::vector<float> seen;
  seen.reserve(z.total() / 4);
  for (int v = 0; v < z.rows; v += 2) {
    const float* row = z.ptr<float>(v);
    for (int u = 0; u < z.cols; u += 2) {
      if (row[u] > 0) seen.push_back(row[u]);
    }
  }
  double z_near = 0, z_far = 1;
  if (!seen.empty()) {
    std::sort(seen.begin(), seen.end());
    z_near = seen[static_cast<size_t>(0.01 * (seen.size() - 1))];
    z_far = seen[static_cast<size_t>(0.99 * (seen.size() - 1))];
    if (z_far - z_near < 1e-4) z_far = z_near + 1e-4;
  }
  cv::Mat level(z.size(), CV_8UC1), valid(z.size(), CV_8UC1);
  for (int v = 0; v < z.rows; ++v) {
    const float* in = z.ptr<float>(v);
    uchar* out = level.ptr<uchar>(v);
    uchar* ok = valid.ptr<uchar>(v);
    for (int u = 0; u < z.cols; ++u) {
      ok[u] = in[u] > 0 ? 255 : 0;
      out[u] = cv::saturate_cast<uchar>(255.0 * (z_far - in[u]) / (z_far - z_near));
    }
  }
  cv::Mat coloured;
  cv::applyColorMap(level, coloured, TurboOrJet());
  cv::Mat canvas = cv::Mat::zeros(z.size(), CV_8UC3);
  coloured.convertTo(coloured, CV_8UC3, kDim);
  coloured.copyTo(canvas, valid);
  *z_near_out = z_near;
  *z_far_out = z_far;
  return canvas;
}

// Rejected candidates: faint crosses only (the reasons are in the reply and the cell page's table).
void DrawRejected(const DebugView3d& view, const std::vector<DebugOverlay3d::Rejected>& rejected, cv::Mat& canvas) {
  for (const DebugOverlay3d::Rejected& r : rejected) {
    const Eigen::Vector3d p_S = r.X_ST.translation();
    if (!view.Visible(p_S)) continue;
    const Eigen::Vector2d uv = view.Project(p_S);
    if (Sane(uv)) cv::drawMarker(canvas, Px(uv), kRejected, cv::MARKER_TILTED_CROSS, 7, 1, cv::LINE_AA);
  }
}

// Instances: silhouette of the posed part mesh (a circle at O without a mesh); their "#id score" labels, anchored
// at the top of the outline, are appended to `labels`.
void DrawInstances(const DebugView3d& view, const DebugOverlay3d& overlay, cv::Mat& canvas,
                   std::vector<LabelRequest>* labels) {
  for (const DebugOverlay3d::Instance& inst : overlay.instances) {
    cv::Point anchor;
    if (overlay.part_mesh_O != nullptr && !overlay.part_mesh_O->triangles.empty()) {
      const auto contours = SilhouetteContours(*overlay.part_mesh_O, inst.X_SO, view);
      if (contours.empty()) continue;
      Outline(canvas, contours, kDebugOverlay3dOutlineBgr, 2);
      cv::Rect bounds = cv::boundingRect(contours[0]);
      for (const auto& c : contours) bounds |= cv::boundingRect(c);
      anchor = cv::Point(bounds.x + bounds.width / 2, bounds.y);
    } else {
      const Eigen::Vector3d p_S = inst.X_SO.translation();
      if (!view.Visible(p_S)) continue;
      anchor = Px(view.Project(p_S));
      cv::circle(canvas, anchor, 6, kDebugOverlay3dOutlineBgr, 2, cv::LINE_AA);
    }
    labels->push_back({absl::StrFormat("#%d %.2f", inst.id, inst.score), anchor, kDebugOverlay3dOutlineBgr, 0.42, 1});
  }
}

// Grasps, best drawn last (on top): gripper footprint, approach arrow pre-grasp -> grasp; their "rank name" labels
// (best first) are appended to `labels`.
void DrawGrasps(const DebugView3d& view, const DebugOverlay3d& overlay, cv::Mat& canvas,
                std::vector<LabelRequest>* labels) {
  const int shown = std::min<int>(overlay.max_grasps, static_cast<int>(overlay.grasps.size()));
  std::vector<LabelRequest> grasp_labels(shown);
  for (int i = shown - 1; i >= 0; --i) {
    const DebugOverlay3d::Grasp& g = overlay.grasps[i];
    const bool best = g.rank == 1;
    const int thick = best ? 2 : 1;
    if (overlay.gripper_mesh_T != nullptr && !overlay.gripper_mesh_T->triangles.empty()) {
      Outline(canvas, SilhouetteContours(*overlay.gripper_mesh_T, g.X_ST, view), kGrasp, 1);
    }
    const Eigen::Vector3d p_grasp_S = g.X_ST.translation();
    const Eigen::Vector3d p_pre_S = g.X_ST * Eigen::Vector3d(0, 0, -overlay.approach_distance_m);
    if (!view.Visible(p_grasp_S)) continue;
    const Eigen::Vector2d at = view.Project(p_grasp_S);
    if (!Sane(at)) continue;
    const bool arrow = view.Visible(p_pre_S) && Sane(view.Project(p_pre_S)) &&
                       (view.Project(p_pre_S) - at).norm() >= 10.0;
    if (arrow) {
      const Eigen::Vector2d from = view.Project(p_pre_S);
      const double tip = std::min(0.35, 10.0 / (from - at).norm());
      cv::arrowedLine(canvas, Px(from), Px(at), kShadow, thick + 2, cv::LINE_AA, 0, tip);
      cv::arrowedLine(canvas, Px(from), Px(at), kGrasp, thick, cv::LINE_AA, 0, tip);
    } else {
      // The approach points (almost) straight into the picture: a crossed circle, as for an arrow seen from behind.
      cv::circle(canvas, Px(at), 7, kShadow, thick + 2, cv::LINE_AA);
      cv::circle(canvas, Px(at), 7, kGrasp, thick, cv::LINE_AA);
      cv::drawMarker(canvas, Px(at), kGrasp, cv::MARKER_TILTED_CROSS, 10, 1, cv::LINE_AA);
    }
    cv::circle(canvas, Px(at), best ? 3 : 2, kGrasp, cv::FILLED, cv::LINE_AA);
    grasp_labels[i] = {absl::StrCat(g.rank, " ", g.label), Px(at), kGrasp, best ? 0.5 : 0.4, best ? 2 : 1};
  }
  for (LabelRequest& l : grasp_labels) {
    if (!l.text.empty()) labels->push_back(std::move(l));
  }
}

// Caption band on top, legend (depth range, colour ramp, what the colours mean) at the bottom.
void DrawCaptionAndLegend(const DebugView3d& view, const std::string& caption, double z_near, double z_far,
                          cv::Mat& canvas) {
  const auto band = [&](int y0, int h) {
    cv::Mat roi = canvas(cv::Rect(0, y0, canvas.cols, h) & cv::Rect(0, 0, canvas.cols, canvas.rows));
    roi.convertTo(roi, -1, 0.35);
  };
  if (!caption.empty()) {
    band(0, 22);
    Text(canvas, caption, cv::Point(6, 16), cv::Scalar(255, 255, 255), 0.45);
  }
  if (canvas.rows > 60 && canvas.cols > 200) {
    const int y = canvas.rows - 20;
    band(y - 4, 24);
    cv::Mat ramp(1, 80, CV_8UC1);
    for (int i = 0; i < 80; ++i) ramp.at<uchar>(0, i) = cv::saturate_cast<uchar>(255 - i * 255 / 79);
    cv::Mat ramp_bgr;
    cv::applyColorMap(ramp, ramp_bgr, TurboOrJet());
    cv::resize(ramp_bgr, ramp_bgr, cv::Size(80, 10), 0, 0, cv::INTER_NEAREST);
    const std::string near = absl::StrFormat("%.3f m", z_near);
    Text(canvas, near, cv::Point(6, y + 10), cv::Scalar(255, 255, 255), 0.38);
    const int bar_x = 6 + 8 * static_cast<int>(near.size());
    if (bar_x + 80 < canvas.cols) ramp_bgr.copyTo(canvas(cv::Rect(bar_x, y + 1, 80, 10)));
    Text(canvas,
         absl::StrFormat("%.3f m   magenta: parts  white: grasps  grey: rejected%s",
                         z_far, view.kind == DebugView3d::Kind::kOrthographicTop ? "  |  top view" : ""),
         cv::Point(bar_x + 86, y + 10), cv::Scalar(255, 255, 255), 0.38);
  }
}

// The caption band on top and the legend band at the bottom (as DrawCaptionAndLegend draws them): no label there.
std::vector<cv::Rect> ReservedBands(const std::string& caption, cv::Size picture) {
  std::vector<cv::Rect> bands;
  if (!caption.empty()) bands.emplace_back(0, 0, picture.width, 22);
  if (picture.height > 60 && picture.width > 200) bands.emplace_back(0, picture.height - 24, picture.width, 24);
  return bands;
}

// The zoom (>= 1, <= max_zoom) that fits a span of `extent` into `size` - 2 margins, 1 when it does not fit.
double FitZoom(const Eigen::Vector2d& extent, cv::Size size, int margin_px, double max_zoom) {
  const double zx = (size.width - 2.0 * margin_px) / std::max(extent.x(), 1e-9);
  const double zy = (size.height - 2.0 * margin_px) / std::max(extent.y(), 1e-9);
  return std::clamp(std::min(zx, zy), 1.0, std::max(1.0, max_zoom));
}

}  // namespace

DebugView3d ZoomDebugView3d(const DebugView3d& view, const std::vector<Eigen::Vector3d>& region_S, int margin_px,
                            double max_zoom) {
  Eigen::AlignedBox2d box;  // the region in picture pixels (pinhole) or in S x, y metres (top view)
  for (const Eigen::Vector3d& p_S : region_S) {
    if (!view.Visible(p_S)) return view;
    const Eigen::Vector2d at = view.kind == DebugView3d::Kind::kPinhole ? view.Project(p_S) : p_S.head<2>();
    if (!Sane(at)) return view;
    box.extend(at);
  }
  if (box.isEmpty()) return view;
  const cv::Size size(view.width_px, view.height_px);
  DebugView3d out = view;
  if (view.kind == DebugView3d::Kind::kOrthographicTop) {
    const double zoom = FitZoom(box.sizes() / view.metres_per_px, size, margin_px, max_zoom);
    out.metres_per_px = view.metres_per_px / zoom;
    out.x0_m = box.center().x() - 0.5 * view.width_px * out.metres_per_px;
    out.y0_m = box.center().y() - 0.5 * view.height_px * out.metres_per_px;
    return out;
  }
  const double zoom = FitZoom(box.sizes(), size, margin_px, max_zoom);
  // Picture pixel q shows old picture pixel c + (q - size / 2) / zoom, c the region's centre.
  const double u0 = box.center().x() - 0.5 * view.width_px / zoom;
  const double v0 = box.center().y() - 0.5 * view.height_px / zoom;
  out.camera.fx_px = view.camera.fx_px * zoom;
  out.camera.fy_px = view.camera.fy_px * zoom;
  out.camera.cx_px = (view.camera.cx_px - u0) * zoom;
  out.camera.cy_px = (view.camera.cy_px - v0) * zoom;
  out.grid_u0_px = view.grid_u0_px + u0 / view.grid_zoom;
  out.grid_v0_px = view.grid_v0_px + v0 / view.grid_zoom;
  out.grid_zoom = view.grid_zoom * zoom;
  return out;
}

Eigen::Vector2d DebugView3d::Project(const Eigen::Vector3d& p_S) const {
  if (kind == Kind::kPinhole) return camera.Project(p_S);
  return Eigen::Vector2d((p_S.x() - x0_m) / metres_per_px, (p_S.y() - y0_m) / metres_per_px);
}

absl::StatusOr<DebugView3d> ChooseDebugView3d(const PointCloud& cloud_S, const PinholeCamera* camera) {
  size_t finite = 0;
  for (const Eigen::Vector3f& p : cloud_S.points) finite += Finite(p);
  if (finite == 0) return absl::InvalidArgumentError("debug picture: the cloud has no finite point");
  DebugView3d view;
  if (camera != nullptr) {
    view.kind = DebugView3d::Kind::kPinhole;
    view.camera = *camera;
    view.width_px = view.grid_width_px = camera->width_px;
    view.height_px = view.grid_height_px = camera->height_px;
    return view;
  }
  if (cloud_S.organized()) {
    // u = fx * (x / z) + cx and v = fy * (y / z) + cy, each a line fit over (a sample of) the grid.
    const size_t step = std::max<size_t>(1, cloud_S.size() / 40000);
    double n = 0, sa = 0, su = 0, saa = 0, sau = 0, sb = 0, sv = 0, sbb = 0, sbv = 0;
    std::vector<std::array<double, 4>> samples;
    for (size_t i = 0; i < cloud_S.size(); i += step) {
      const Eigen::Vector3f& p = cloud_S.points[i];
      if (!Finite(p) || !(p.z() > 1e-6)) continue;
      const double a = p.x() / p.z(), b = p.y() / p.z();
      const auto row = i / cloud_S.width;  // integer: the pixel's row
      const double u = static_cast<double>(i % cloud_S.width), v = static_cast<double>(row);
      samples.push_back({a, b, u, v});
      n += 1;
      sa += a, su += u, saa += a * a, sau += a * u;
      sb += b, sv += v, sbb += b * b, sbv += b * v;
    }
    const double da = n * saa - sa * sa, db = n * sbb - sb * sb;
    if (n >= 10 && da > 1e-12 && db > 1e-12) {
      PinholeCamera c;
      c.width_px = cloud_S.width;
      c.height_px = cloud_S.height;
      c.fx_px = (n * sau - sa * su) / da;
      c.cx_px = (su - c.fx_px * sa) / n;
      c.fy_px = (n * sbv - sb * sv) / db;
      c.cy_px = (sv - c.fy_px * sb) / n;
      double sq = 0;
      for (const auto& s : samples) {
        const double du = c.fx_px * s[0] + c.cx_px - s[2], dv = c.fy_px * s[1] + c.cy_px - s[3];
        sq += du * du + dv * dv;
      }
      if (c.fx_px > 0 && c.fy_px > 0 && std::sqrt(sq / n) < 2.0) {
        view.kind = DebugView3d::Kind::kPinhole;
        view.camera = c;
        view.width_px = view.grid_width_px = c.width_px;
        view.height_px = view.grid_height_px = c.height_px;
        view.fitted = true;
        return view;
      }
    }
  }
  // Orthographic top view along S +Z, the longer side 760 px plus a margin.
  Eigen::AlignedBox2d box;
  for (const Eigen::Vector3f& p : cloud_S.points) {
    if (Finite(p)) box.extend(Eigen::Vector2d(p.x(), p.y()));
  }
  const Eigen::Vector2d size = box.sizes().cwiseMax(1e-3);
  constexpr int kMargin = 20;
  view.kind = DebugView3d::Kind::kOrthographicTop;
  view.metres_per_px = std::max(size.x(), size.y()) / 760.0;
  view.x0_m = box.min().x() - kMargin * view.metres_per_px;
  view.y0_m = box.min().y() - kMargin * view.metres_per_px;
  view.width_px = static_cast<int>(std::ceil(size.x() / view.metres_per_px)) + 2 * kMargin;
  view.height_px = static_cast<int>(std::ceil(size.y() / view.metres_per_px)) + 2 * kMargin;
  return view;
}

absl::StatusOr<cv::Mat> RenderDebugOverlay3d(const PointCloud& cloud_S, const DebugView3d& view,
                                            const DebugOverlay3d& overlay, DebugLabelLayout* layout) {
  if (view.width_px <= 0 || view.height_px <= 0 || view.width_px > 8192 || view.height_px > 8192) {
    return absl::InvalidArgumentError("debug picture: the view must be 1..8192 px on each side");
  }
  double z_near = 0, z_far = 1;
  cv::Mat canvas = DepthColourCanvas(cloud_S, view, &z_near, &z_far);
  DrawRejected(view, overlay.rejected, canvas);
  std::vector<LabelRequest> labels, instance_labels;  // grasps' labels first: they get the nearest spots
  DrawInstances(view, overlay, canvas, &instance_labels);
  DrawGrasps(view, overlay, canvas, &labels);
  labels.insert(labels.end(), instance_labels.begin(), instance_labels.end());
  DrawCaptionAndLegend(view, overlay.caption, z_near, z_far, canvas);
  const DebugLabelLayout placed = DrawLabels(labels, ReservedBands(overlay.caption, canvas.size()), canvas);
  if (layout != nullptr) *layout = placed;
  return canvas;
}
absl::StatusOr<std::string> RenderDebugOverlay3dPng(const PointCloud& cloud_S, const DebugView3d& view,
                                                   const DebugOverlay3d& overlay) {
  absl::StatusOr<cv::Mat> canvas = RenderDebugOverlay3d(cloud_S, view, overlay);
  if (!canvas.ok()) return canvas.status();
  std::vector<uchar> png;
  if (!cv::imencode(".png", *canvas, png)) return absl::InternalError("PNG encoding of the debug picture failed");
  return std::string(png.begin(), png.end());
}

}  // namespace binpick
