#include "clients/cell/sensor_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "engine/common/file_contents.h"

namespace binpick::cell {
namespace fs = std::filesystem;

absl::StatusOr<DepthIntrinsics> ReadDepthIntrinsicsFile(const std::string& path) {
  const absl::StatusOr<std::string> text = ReadFileContents(path);
  if (!text.ok()) return absl::NotFoundError("cannot read depth intrinsics " + path);
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  DepthIntrinsics k;
  const std::pair<const char*, double*> fields[] = {{"fx_px", &k.fx_px}, {"fy_px", &k.fy_px}, {"cx_px", &k.cx_px},
                                                    {"cy_px", &k.cy_px}, {"depth_scale_m", &k.depth_scale_m}};
  for (const auto& [key, value] : fields) {
    if (j.is_discarded() || !j.is_object() || !j.contains(key) || !j[key].is_number()) {
      return absl::InvalidArgumentError(path + ": expected {fx_px,fy_px,cx_px,cy_px,depth_scale_m} (numbers)");
    }
    *value = j[key].get<double>();
  }
  if (!(k.fx_px > 0) || !(k.fy_px > 0) || !(k.depth_scale_m > 0)) {
    return absl::InvalidArgumentError(path + ": fx_px, fy_px and depth_scale_m must be > 0");
  }
  return k;
}

namespace {

bool IsImageFile(const fs::path& path, bool depth) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || (!depth && (ext == ".jpg" || ext == ".jpeg"));
}

// From the PNG header (signature, IHDR): width, height, bit depth 16 and colour type 0 (gray).
absl::Status CheckDepthPng(const std::string& bytes, const std::string& path, int* width, int* height) {
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 33 || bytes.compare(0, 8, kSignature, 8) != 0 || bytes.compare(12, 4, "IHDR") != 0) {
    return absl::InvalidArgumentError(path + " is not a PNG file");
  }
  const auto be32 = [&](size_t at) {
    return (uint32_t(uint8_t(bytes[at])) << 24) | (uint32_t(uint8_t(bytes[at + 1])) << 16) |
           (uint32_t(uint8_t(bytes[at + 2])) << 8) | uint32_t(uint8_t(bytes[at + 3]));
  };
  *width = static_cast<int>(be32(16));
  *height = static_cast<int>(be32(20));
  if (uint8_t(bytes[24]) != 16 || uint8_t(bytes[25]) != 0) {
    return absl::InvalidArgumentError(path + " is not a 16-bit gray PNG (a depth image); bit depth " +
                                      std::to_string(uint8_t(bytes[24])) + ", colour type " +
                                      std::to_string(uint8_t(bytes[25])));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::unique_ptr<FolderReplaySource>> FolderReplaySource::Open(const std::string& folder, bool depth,
                                                                            const std::string& intrinsics_path) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return absl::NotFoundError("replay folder " + folder + " does not exist");
  // NOLINTNEXTLINE(modernize-make-unique): the constructor is private
  auto source = std::unique_ptr<FolderReplaySource>(new FolderReplaySource());
  source->folder_ = folder;
  source->depth_ = depth;
  source->intrinsics_path_ = intrinsics_path;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    if (IsImageFile(entry.path(), depth)) source->files_.push_back(entry.path().string());
  }
  std::sort(source->files_.begin(), source->files_.end());
  if (source->files_.empty()) {
    return absl::InvalidArgumentError("replay folder " + folder +
                                      (depth ? " holds no .png depth image" : " holds no .png/.jpg image"));
  }
  return source;
}

absl::StatusOr<std::unique_ptr<FolderReplaySource>> FolderReplaySource::OpenFiles(
    const std::vector<std::string>& files, bool depth, const std::string& intrinsics_path) {
  if (files.empty()) return absl::InvalidArgumentError("replay: the file list is empty");
  std::error_code ec;
  for (const std::string& f : files) {
    if (!fs::is_regular_file(f, ec)) return absl::NotFoundError("replay file " + f + " does not exist");
  }
  // NOLINTNEXTLINE(modernize-make-unique): the constructor is private
  auto source = std::unique_ptr<FolderReplaySource>(new FolderReplaySource());
  source->files_ = files;
  source->depth_ = depth;
  source->intrinsics_path_ = intrinsics_path;
  return source;
}

absl::StatusOr<std::optional<SensorFrame>> FolderReplaySource::Next() {
  if (next_ >= files_.size()) return std::optional<SensorFrame>();
  const std::string& path = files_[next_++];
  absl::StatusOr<std::string> bytes = ReadFileContents(path);
  if (!bytes.ok()) return absl::NotFoundError("cannot read " + path);
  SensorFrame frame;
  frame.data = *std::move(bytes);
  frame.label = fs::path(path).filename().string();
  if (depth_) {
    if (absl::Status s = CheckDepthPng(frame.data, path, &frame.width_px, &frame.height_px); !s.ok()) return s;
    const std::string beside = fs::path(path).replace_extension(".json").string();
    std::error_code ec;
    const std::string k_path = fs::is_regular_file(beside, ec) ? beside : intrinsics_path_;
    if (k_path.empty()) {
      return absl::NotFoundError("no intrinsics for " + path + ": put " + beside +
                                 " beside it or give sensor.intrinsics");
    }
    absl::StatusOr<DepthIntrinsics> k = ReadDepthIntrinsicsFile(k_path);
    if (!k.ok()) return k.status();
    frame.depth = true;
    frame.fx_px = k->fx_px;
    frame.fy_px = k->fy_px;
    frame.cx_px = k->cx_px;
    frame.cy_px = k->cy_px;
    frame.depth_scale_m = k->depth_scale_m;
  }
  return std::optional<SensorFrame>(std::move(frame));
}

std::string FolderReplaySource::Describe() const {
  const std::string what = depth_ ? " depth images" : " images";
  if (folder_.empty()) return absl::StrCat("replay of ", files_.size(), what, " (file list)");
  return absl::StrCat("replay of ", files_.size(), what, " in ", folder_);
}

absl::StatusOr<cv::Mat> RenderConveyorAtPoses(const PlanarShape& shape, const SyntheticConveyorParams& params,
                                              const std::vector<PlanePose2d>& poses_W, uint32_t noise_seed) {
  if (params.lamps < 1 || params.lamps > 4) return absl::InvalidArgumentError("lamps must be 1..4");
  if (shape.rings.empty()) return absl::InvalidArgumentError("shape has no outline");
  const cv::Matx33d H_WI = params.H_WI == cv::Matx33d::eye() ? SeedConveyorHomography() : params.H_WI;
  const cv::Matx33d H_IW = H_WI.inv();
  const cv::Rect image_rect(0, 0, params.size_px.width, params.size_px.height);
  const cv::Rect belt = params.belt_px & image_rect;
  constexpr int kSuper = 4, kShift = 4;
  // Part coverage, anti-aliased by 4x supersampling of the whole image.
  cv::Mat ss = cv::Mat::zeros(params.size_px.height * kSuper, params.size_px.width * kSuper, CV_8UC1);
  for (const PlanePose2d& pose : poses_W) {
    const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
    std::vector<std::vector<cv::Point>> rings_ss;
    for (const auto& ring : shape.rings) {
      std::vector<cv::Point> r;
      for (const cv::Point2d& p_O : ring) {
        const cv::Point2d p_W(pose.x_m + c * p_O.x - s * p_O.y, pose.y_m + s * p_O.x + c * p_O.y);
        absl::StatusOr<cv::Point2d> p_I = ApplyHomography(H_IW, p_W);
        if (!p_I.ok()) return p_I.status();
        const cv::Point2d q = (*p_I + cv::Point2d(0.5, 0.5)) * kSuper - cv::Point2d(0.5, 0.5);
        r.emplace_back(cvRound(q.x * (1 << kShift)), cvRound(q.y * (1 << kShift)));
      }
      rings_ss.push_back(std::move(r));
    }
    cv::fillPoly(ss, rings_ss, cv::Scalar(255), cv::LINE_8, kShift);
  }
  cv::Mat coverage8, coverage;
  cv::resize(ss, coverage8, params.size_px, 0, 0, cv::INTER_AREA);
  coverage8.convertTo(coverage, CV_32F, 1.0 / 255.0);

  std::mt19937 rng(noise_seed);
  const double lamp = 0.25 * params.lamps;
  const double ambient = params.time_of_day == TimeOfDay::kDay ? 0.35 : params.time_of_day == TimeOfDay::kNoon ? 0.55 : 0.0;
  const double slope_u = 0.9 / (params.lamps + 0.5) * std::uniform_real_distribution<double>(-1, 1)(rng);
  const double read_noise = 1.0 + 1.5 / std::max(0.2, lamp + ambient);
  constexpr double kExposure = 170.0, kBelt = 0.18, kPart = 0.74, kRail = 0.6;
  cv::Mat radiance(params.size_px, CV_32F);
  for (int v = 0; v < radiance.rows; ++v) {
    float* row = radiance.ptr<float>(v);
    const float* cov = coverage.ptr<float>(v);
    for (int u = 0; u < radiance.cols; ++u) {
      const double x = u / double(radiance.cols) - 0.5, y = v / double(radiance.rows) - 0.5;
      const double irradiance = (lamp * std::max(0.05, 1.0 + slope_u * 2 * x) + ambient) * (1.0 - 0.35 * (x * x + y * y));
      const bool on_belt = belt.contains(cv::Point(u, v));
      const double albedo = on_belt ? kBelt * (1 - cov[u]) + kPart * cov[u] : kRail;
      row[u] = static_cast<float>(kExposure * albedo * irradiance);
    }
  }
  cv::GaussianBlur(radiance, radiance, cv::Size(5, 5), 0.7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  cv::Mat gray(params.size_px, CV_8UC1);
  for (int v = 0; v < radiance.rows; ++v) {
    const float* row = radiance.ptr<float>(v);
    uchar* o = gray.ptr<uchar>(v);
    for (int u = 0; u < radiance.cols; ++u) {
      const double sigma = std::sqrt(read_noise * read_noise + 0.35 * 0.35 * std::max(0.0f, row[u]));
      o[u] = cv::saturate_cast<uchar>(row[u] + sigma * normal(rng));
    }
  }
  return gray;
}

SyntheticBeltSource::SyntheticBeltSource(SyntheticBeltOptions options, PlanarShape shape)
    : options_(std::move(options)), shape_(std::move(shape)), rng_(options_.seed) {
  params_.lamps = options_.lamps;
  params_.time_of_day = options_.time_of_day;
  const Eigen::AlignedBox3d box = shape_.mesh_O.Bounds();
  top_z_m_ = box.isEmpty() ? 0.0 : box.max().z();
}

absl::StatusOr<std::unique_ptr<SyntheticBeltSource>> SyntheticBeltSource::Create(const SyntheticBeltOptions& options) {
  if (options.total_parts < 0 || options.max_on_belt < 1) {
    return absl::InvalidArgumentError("synthetic belt: total_parts must be >= 0 and max_on_belt >= 1");
  }
  if (options.lamps < 1 || options.lamps > 4) return absl::InvalidArgumentError("synthetic belt: lamps must be 1..4");
  for (PlanarShape& shape : MakeAllPlanarTestShapes()) {
    if (shape.name == options.shape) {
      auto source = std::unique_ptr<SyntheticBeltSource>(new SyntheticBeltSource(options, std::move(shape)));
      if (absl::Status s = source->TopUp(); !s.ok()) return s;
      return source;
    }
  }
  return absl::InvalidArgumentError("synthetic belt: unknown shape '" + options.shape +
                                    "' (l_pipe_joint, t_bracket, notched_washer)");
}

absl::Status SensorSource::Shake() {
  return absl::UnimplementedError(Describe() + " cannot be shaken");
}

absl::Status SyntheticBeltSource::Shake() {
  // The parts in view leave their places and are put down again where TopUp puts newly fed parts.
  const int in_view = static_cast<int>(on_belt_.size());
  on_belt_.clear();
  fed_ -= in_view;
  if (absl::Status s = TopUp(); !s.ok()) return s;
  ++shakes_;
  last_shake_ = absl::StrCat("belt shaken: ", on_belt_.size(), " parts scattered");
  if (static_cast<int>(on_belt_.size()) < in_view) {
    absl::StrAppend(&last_shake_, " (", in_view - static_cast<int>(on_belt_.size()),
                    " wait to be fed again: no free place)");
  }
  return absl::OkStatus();
}

absl::Status SyntheticBeltSource::TopUp() {
  const cv::Matx33d H_WI = SeedConveyorHomography();
  const cv::Matx33d H_IW = H_WI.inv();
  const cv::Rect belt = params_.belt_px;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  // Footprint of a pose in the image: bounding box of the projected outline.
  const auto footprint = [&](const PlanePose2d& pose, cv::Point2d* lo, cv::Point2d* hi) {
    *lo = cv::Point2d(1e9, 1e9);
    *hi = cv::Point2d(-1e9, -1e9);
    const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
    for (const cv::Point2d& p_O : shape_.rings[0]) {
      absl::StatusOr<cv::Point2d> p_I =
          ApplyHomography(H_IW, cv::Point2d(pose.x_m + c * p_O.x - s * p_O.y, pose.y_m + s * p_O.x + c * p_O.y));
      if (!p_I.ok()) return false;
      *lo = cv::Point2d(std::min(lo->x, p_I->x), std::min(lo->y, p_I->y));
      *hi = cv::Point2d(std::max(hi->x, p_I->x), std::max(hi->y, p_I->y));
    }
    return true;
  };
  while (fed_ < options_.total_parts && static_cast<int>(on_belt_.size()) < options_.max_on_belt) {
    bool placed = false;
    for (int attempt = 0; attempt < 300 && !placed; ++attempt) {
      absl::StatusOr<cv::Point2d> c_W =
          ApplyHomography(H_WI, cv::Point2d(belt.x + uni(rng_) * belt.width, belt.y + uni(rng_) * belt.height));
      if (!c_W.ok()) continue;
      const PlanePose2d pose{c_W->x, c_W->y, WrapAngle((uni(rng_) * 2.0 - 1.0) * M_PI)};
      cv::Point2d lo, hi;
      if (!footprint(pose, &lo, &hi)) continue;
      const double margin = 6.0;
      if (lo.x < belt.x + margin || lo.y < belt.y + margin || hi.x > belt.br().x - 1 - margin ||
          hi.y > belt.br().y - 1 - margin) {
        continue;
      }
      const cv::Point2d centre = 0.5 * (lo + hi);
      const double r = 0.5 * cv::norm(hi - lo);
      bool overlaps = false;
      for (const PlanePose2d& other : on_belt_) {
        cv::Point2d olo, ohi;
        footprint(other, &olo, &ohi);
        overlaps |= cv::norm(0.5 * (olo + ohi) - centre) < r + 0.5 * cv::norm(ohi - olo) + 6.0;
      }
      if (overlaps) continue;
      on_belt_.push_back(pose);
      ++fed_;
      placed = true;
    }
    if (!placed) {
      if (on_belt_.empty()) return absl::InternalError("synthetic belt: cannot place a part on an empty belt");
      break;  // the belt is full; the rest waits upstream
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::optional<SensorFrame>> SyntheticBeltSource::Next() {
  if (absl::Status s = TopUp(); !s.ok()) return s;
  absl::StatusOr<cv::Mat> gray = RenderConveyorAtPoses(shape_, params_, on_belt_, options_.seed * 7919u + frames_);
  if (!gray.ok()) return gray.status();
  SensorFrame frame;
  frame.raw_gray8 = true;
  frame.width_px = gray->cols;
  frame.height_px = gray->rows;
  frame.data.assign(reinterpret_cast<const char*>(gray->data), gray->total());
  frame.label = absl::StrCat("synthetic #", ++frames_, " (", on_belt_.size(), " on belt, ", waiting(), " waiting)");
  return std::optional<SensorFrame>(std::move(frame));
}

std::string SyntheticBeltSource::Describe() const {
  return absl::StrCat("synthetic belt: ", options_.total_parts, " x ", shape_.name, ", at most ",
                      options_.max_on_belt, " in view, ", options_.lamps, " lamps, ",
                      TimeOfDayName(options_.time_of_day), ", seed ", options_.seed);
}

bool SyntheticBeltSource::TryGrasp(const Eigen::Isometry3d& X_WT) {
  // The TCP approaches along its own +Z: it must point down within max_tilt_deg.
  const Eigen::Vector3d z_T_W = X_WT.linear().col(2);
  if (-z_T_W.z() < std::cos(options_.max_tilt_deg * M_PI / 180.0)) return false;
  const Eigen::Vector3d p_WT = X_WT.translation();
  if (p_WT.z() < -0.01 || p_WT.z() > top_z_m_ + 0.03) return false;
  for (size_t i = 0; i < on_belt_.size(); ++i) {
    const PlanePose2d& pose = on_belt_[i];
    const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
    const double dx = p_WT.x() - pose.x_m, dy = p_WT.y() - pose.y_m;
    const cv::Point2f p_O(static_cast<float>(c * dx + s * dy), static_cast<float>(-s * dx + c * dy));
    std::vector<cv::Point2f> outer(shape_.rings[0].begin(), shape_.rings[0].end());
    if (cv::pointPolygonTest(outer, p_O, true) < -options_.grasp_tolerance_m) continue;
    bool in_hole = false;
    for (size_t h = 1; h < shape_.rings.size(); ++h) {
      std::vector<cv::Point2f> hole(shape_.rings[h].begin(), shape_.rings[h].end());
      in_hole |= cv::pointPolygonTest(hole, p_O, true) > options_.grasp_tolerance_m;
    }
    if (in_hole) continue;
    on_belt_.erase(on_belt_.begin() + static_cast<long>(i));
    ++held_;
    return true;
  }
  return false;
}

void SyntheticBeltSource::Release(const Eigen::Isometry3d& X_WT) {
  if (held_ > 0) {
    --held_;
    ++delivered_;
  }
}

}  // namespace binpick::cell
