#include "engine/calibration/pattern_calibration.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "engine/calibration/rigid_point_fit.h"

namespace binpick {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = M_PI / 180.0;
constexpr double kCentreHeight = 0.030;  // sphere centres above the plate top (the documented pattern)

Eigen::Isometry3d TrueX_WS() {  // a sensor 1.2 m above the bin, looking down
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(M_PI - 0.08, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  X_WS.translation() = Eigen::Vector3d(0.8, -0.1, 1.2);
  return X_WS;
}

Eigen::Isometry3d TrueX_WP() {  // the pattern lying in the bin, yawed
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  X_WP.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WP.translation() = Eigen::Vector3d(0.55, -0.28, 0.06);
  return X_WP;
}

double AngleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

// What a 3D sensor at the origin of S sees of the pattern at X_SP: rays through a 2 mm grid on the plate, each
// hitting the nearest sphere or the plate top (z_P = -kCentreHeight), with per-axis Gaussian noise (metres).
// `extra_p_PC` adds spheres that are not part of the pattern (clutter); `skip` hides pattern spheres.
std::vector<Eigen::Vector3d> SyntheticPatternCloud(const Eigen::Isometry3d& X_SP, const SpherePattern& pattern,
                                                   double sigma, uint32_t seed,
                                                   const std::vector<Eigen::Vector3d>& extra_p_PC = {},
                                                   const std::vector<int>& skip = {}) {
  std::vector<Eigen::Vector3d> centres_S;
  for (size_t i = 0; i < pattern.p_PC.size(); ++i) {
    if (std::find(skip.begin(), skip.end(), static_cast<int>(i)) == skip.end()) {
      centres_S.push_back(X_SP * pattern.p_PC[i]);
    }
  }
  for (const auto& p : extra_p_PC) centres_S.push_back(X_SP * p);
  const double r = pattern.sphere_radius_m;
  const Eigen::Vector3d n_S = X_SP.linear().col(2);
  const Eigen::Vector3d o_S = X_SP * Eigen::Vector3d(0, 0, -kCentreHeight);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<Eigen::Vector3d> cloud;
  for (double x = -0.06; x <= 0.60; x += 0.002) {
    for (double y = -0.06; y <= 0.40; y += 0.002) {
      const Eigen::Vector3d u = (X_SP * Eigen::Vector3d(x, y, -kCentreHeight)).normalized();  // ray direction
      double t_best = n_S.dot(o_S) / n_S.dot(u);                                              // plate hit
      for (const auto& c : centres_S) {
        const double b = u.dot(c);
        const double disc = b * b - (c.squaredNorm() - r * r);
        if (disc >= 0.0) t_best = std::min(t_best, b - std::sqrt(disc));
      }
      cloud.push_back(t_best * u + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
  }
  return cloud;
}

Eigen::Isometry3d TrueX_SP() { return TrueX_WS().inverse() * TrueX_WP(); }

TEST(PatternCalibration, DefaultPatternIsValidAndAsymmetric) {
  EXPECT_TRUE(ValidateSpherePattern(DefaultSpherePattern()).ok()) << ValidateSpherePattern(DefaultSpherePattern());
}

TEST(PatternCalibration, RejectsSymmetricOrTooSmallPattern) {
  SpherePattern square;
  square.p_PC = {{0, 0, 0}, {0.3, 0, 0}, {0.3, 0.3, 0}, {0, 0.3, 0}};
  absl::Status s = ValidateSpherePattern(square);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("ambiguous"), std::string::npos) << s;
  SpherePattern three = DefaultSpherePattern();
  three.p_PC.resize(3);
  EXPECT_EQ(ValidateSpherePattern(three).code(), absl::StatusCode::kInvalidArgument);
}

TEST(PatternCalibration, SensorToWorldIsPatternTaughtTimesInverseMeasured) {
  absl::StatusOr<Eigen::Isometry3d> X_WS = SensorToWorldFromPattern(TrueX_WP(), TrueX_SP());
  ASSERT_TRUE(X_WS.ok()) << X_WS.status();
  EXPECT_LT((X_WS->matrix() - TrueX_WS().matrix()).norm(), 1e-12);
}

TEST(PatternCalibration, SensorToWorldRejectsNaNAndNonRotation) {
  Eigen::Isometry3d bad = TrueX_SP();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SensorToWorldFromPattern(TrueX_WP(), bad).status().code(), absl::StatusCode::kInvalidArgument);
  Eigen::Isometry3d scaled = TrueX_WP();
  scaled.linear() *= 1.01;
  EXPECT_EQ(SensorToWorldFromPattern(scaled, TrueX_SP()).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PatternCalibration, SphereFitFindsCentreOfNoisyCapDespiteOutliers) {
  const double r = 0.020;
  const Eigen::Vector3d p_SC(0.05, -0.02, 1.1);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.2 * kMm);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  while (pts.size() < 600) {  // the cap facing the sensor at the origin (within 70 deg of the view ray)
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    if (d.norm() > 1.0 || d.norm() < 0.1) continue;
    d.normalize();
    if (d.dot(-p_SC.normalized()) < std::cos(70 * kDeg)) continue;
    pts.push_back(p_SC + r * d + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  absl::StatusOr<SphereFit> clean = FitSphereKnownRadius(pts, r);
  ASSERT_TRUE(clean.ok()) << clean.status();
  EXPECT_LT((clean->p_SC - p_SC).norm(), 0.05 * kMm);
  EXPECT_NEAR(clean->rms_m, 0.2 * kMm, 0.05 * kMm);
  // 20 % gross outliers (spray in front of the ball) must not move the centre by more than 0.1 mm.
  for (int i = 0; i < 150; ++i) {
    pts.push_back(p_SC + Eigen::Vector3d(u(rng) * 0.03, u(rng) * 0.03, -0.025 - 0.01 * std::abs(u(rng))));
  }
  absl::StatusOr<SphereFit> robust = FitSphereKnownRadius(pts, r);
  ASSERT_TRUE(robust.ok()) << robust.status();
  EXPECT_LT((robust->p_SC - p_SC).norm(), 0.1 * kMm);
  EXPECT_LE(robust->num_inliers, 600 + 20);
  EXPECT_GE(robust->num_inliers, 590);
}

TEST(PatternCalibration, SphereFitRejectsTooFewPointsAndNaN) {
  std::vector<Eigen::Vector3d> pts(30, Eigen::Vector3d(0, 0, 1));
  for (int i = 0; i < 30; ++i) pts[i] += 0.01 * Eigen::Vector3d(std::cos(i), std::sin(i), 0);
  EXPECT_EQ(FitSphereKnownRadius({pts.begin(), pts.begin() + 5}, 0.02).status().code(),
            absl::StatusCode::kInvalidArgument);
  pts[3].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(FitSphereKnownRadius(pts, 0.02).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(FitSphereKnownRadius(pts, -1.0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PatternCalibration, ClusteringFindsEverySphereOfThePattern) {
  const SpherePattern pattern = DefaultSpherePattern();
  const Eigen::Isometry3d X_SP = TrueX_SP();
  const std::vector<Eigen::Vector3d> cloud = SyntheticPatternCloud(X_SP, pattern, 0.2 * kMm, 5);
  absl::StatusOr<std::vector<SphereFit>> spheres = FindSpheresByClustering(cloud, pattern.sphere_radius_m);
  ASSERT_TRUE(spheres.ok()) << spheres.status();
  ASSERT_EQ(spheres->size(), pattern.p_PC.size());
  for (size_t i = 0; i < pattern.p_PC.size(); ++i) {
    double nearest = 1e9;
    for (const SphereFit& s : *spheres) nearest = std::min(nearest, (s.p_SC - X_SP * pattern.p_PC[i]).norm());
    EXPECT_LT(nearest, 0.1 * kMm) << "sphere " << i;
  }
}

TEST(PatternCalibration, RegionsRefineRoughGuesses) {
  const SpherePattern pattern = DefaultSpherePattern();
  const Eigen::Isometry3d X_SP = TrueX_SP();
  const std::vector<Eigen::Vector3d> cloud = SyntheticPatternCloud(X_SP, pattern, 0.2 * kMm, 6);
  std::vector<Eigen::Vector3d> guesses;
  for (const auto& p : pattern.p_PC) guesses.push_back(X_SP * p + Eigen::Vector3d(0.006, -0.004, 0.005));
  absl::StatusOr<std::vector<SphereFit>> spheres = FindSpheresInRegions(cloud, guesses, pattern.sphere_radius_m);
  ASSERT_TRUE(spheres.ok()) << spheres.status();
  for (size_t i = 0; i < guesses.size(); ++i) {
    EXPECT_LT(((*spheres)[i].p_SC - X_SP * pattern.p_PC[i]).norm(), 0.1 * kMm) << "sphere " << i;
  }
  // A guess far from any sphere names its region in the error.
  guesses.emplace_back(2.0, 2.0, 2.0);
  absl::StatusOr<std::vector<SphereFit>> missing = FindSpheresInRegions(cloud, guesses, pattern.sphere_radius_m);
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(missing.status().message().find("centre 6"), std::string::npos) << missing.status();
}

// Largest displacement between the true and the estimated mapping over the bin box (600 x 400 x 200 mm around
// the pattern); a rigid error's displacement is convex, so a corner is the worst point.
double BinError(const Eigen::Isometry3d& X_WS_est, const Eigen::Isometry3d& X_WS) {
  double worst = 0.0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p_W = TrueX_WP() * Eigen::Vector3d(c & 1 ? 0.57 : -0.03, c & 2 ? 0.37 : -0.03, 0.0) +
                                Eigen::Vector3d(0, 0, c & 4 ? 0.2 : 0.0);
    worst = std::max(worst, (X_WS_est * (X_WS.inverse() * p_W) - p_W).norm());
  }
  return worst;
}

// The accuracy figure on the pattern path: cloud noise 0.2 mm per point per axis, the robot touching
// each sphere centre with a cup tool at 0.1 mm per axis. In every trial the mapping error over the bin is below
// 0.5 mm and the rotation error below 0.05 deg; the translation of X_WS itself (the sensor origin, 1.2 m above
// the pattern, so it carries the rotation error times that lever) is below 0.5 mm as RMS over the trials and
// below 0.75 mm in the worst trial. Both the seed's user-frame form and the point form are checked.
TEST(PatternCalibration, SensorToWorldWithinHalfMillimetreFromNoisyCloudAndRobot) {
  const SpherePattern pattern = DefaultSpherePattern();
  const Eigen::Isometry3d X_WS = TrueX_WS(), X_WP = TrueX_WP(), X_SP = TrueX_SP();
  constexpr int kTrials = 6;
  double worst_bin = 0.0, worst_r = 0.0, worst_t = 0.0, sum2_t = 0.0, worst_sphere = 0.0;
  for (uint32_t trial = 0; trial < kTrials; ++trial) {
    const std::vector<Eigen::Vector3d> cloud = SyntheticPatternCloud(X_SP, pattern, 0.2 * kMm, 20 + trial);
    absl::StatusOr<PatternMeasurement> measured = MeasureSpherePatternInCloud(cloud, pattern);
    ASSERT_TRUE(measured.ok()) << measured.status();
    ASSERT_EQ(measured->num_matched, 6);
    EXPECT_LT(measured->rms_m, 0.1 * kMm);
    for (size_t a = 0; a < measured->spheres.size(); ++a) {
      worst_sphere = std::max(
          worst_sphere, (measured->spheres[a].p_SC - X_SP * pattern.p_PC[measured->pattern_index[a]]).norm());
    }

    std::mt19937 rng(700 + trial);
    std::normal_distribution<double> robot(0.0, 0.1 * kMm);
    std::vector<Eigen::Vector3d> touched_W;
    for (const Eigen::Vector3d& p_PC : pattern.p_PC) {
      touched_W.push_back(X_WP * p_PC + Eigen::Vector3d(robot(rng), robot(rng), robot(rng)));
    }
    // User-frame form: X_WP from the touched centres, then the seed's X_WS = X_WP * X_SP^-1.
    const Eigen::Isometry3d X_WP_taught = KabschRigidFit(pattern.p_PC, touched_W);
    absl::StatusOr<Eigen::Isometry3d> X_WS_frame = SensorToWorldFromPattern(X_WP_taught, measured->X_SP);
    ASSERT_TRUE(X_WS_frame.ok()) << X_WS_frame.status();

    // Point form: sphere centres in S against the touched centres in W.
    std::vector<Eigen::Vector3d> centres_S, touched_by_found;
    for (size_t a = 0; a < measured->spheres.size(); ++a) {
      centres_S.push_back(measured->spheres[a].p_SC);
      touched_by_found.push_back(touched_W[measured->pattern_index[a]]);
    }
    absl::StatusOr<RigidPointFit> fit = FitRigidTransform(centres_S, touched_by_found);
    ASSERT_TRUE(fit.ok()) << fit.status();

    for (const Eigen::Isometry3d& X_WS_est : {*X_WS_frame, fit->X_WS}) {
      const double t = (X_WS_est.translation() - X_WS.translation()).norm();
      worst_bin = std::max(worst_bin, BinError(X_WS_est, X_WS));
      worst_r = std::max(worst_r, AngleBetween(X_WS_est, X_WS));
      worst_t = std::max(worst_t, t);
      sum2_t += t * t;
    }
  }
  const double rms_t = std::sqrt(sum2_t / (2 * kTrials));
  std::printf("[ figures  ] pattern path, %d trials: sphere centres worst %.3f mm; X_WS bin error worst %.3f mm, "
              "rotation worst %.4f deg, sensor-origin translation RMS %.3f mm (worst %.3f)\n",
              kTrials, worst_sphere / kMm, worst_bin / kMm, worst_r / kDeg, rms_t / kMm, worst_t / kMm);
  EXPECT_LT(worst_sphere, 0.1 * kMm);
  EXPECT_LT(worst_bin, 0.5 * kMm);
  EXPECT_LT(worst_r, 0.05 * kDeg);
  EXPECT_LT(rms_t, 0.5 * kMm);
  EXPECT_LT(worst_t, 0.75 * kMm);
}

TEST(PatternCalibration, MatchesWithOneSphereHiddenAndOneForeignSphere) {
  const SpherePattern pattern = DefaultSpherePattern();
  const Eigen::Isometry3d X_SP = TrueX_SP();
  const std::vector<Eigen::Vector3d> cloud =
      SyntheticPatternCloud(X_SP, pattern, 0.2 * kMm, 8, {{0.25, 0.06, 0.0}}, {4});
  absl::StatusOr<PatternMeasurement> measured = MeasureSpherePatternInCloud(cloud, pattern);
  ASSERT_TRUE(measured.ok()) << measured.status();
  EXPECT_EQ(measured->spheres.size(), 6u);  // 5 of the pattern + the foreign one
  EXPECT_EQ(measured->num_matched, 5);
  EXPECT_EQ(std::count(measured->pattern_index.begin(), measured->pattern_index.end(), -1), 1);
  EXPECT_DOUBLE_EQ(measured->residuals_m[4], -1.0);
  EXPECT_LT((measured->X_SP.translation() - X_SP.translation()).norm(), 0.2 * kMm);
  EXPECT_LT(AngleBetween(measured->X_SP, X_SP), 0.02 * kDeg);
}

TEST(PatternCalibration, ReportsPatternNotFoundForAWrongLayout) {
  SpherePattern other = DefaultSpherePattern();
  for (auto& p : other.p_PC) p *= 0.8;  // a smaller plate: no centre distance matches
  const std::vector<Eigen::Vector3d> cloud = SyntheticPatternCloud(TrueX_SP(), other, 0.2 * kMm, 9);
  absl::StatusOr<PatternMeasurement> measured = MeasureSpherePatternInCloud(cloud, DefaultSpherePattern());
  EXPECT_EQ(measured.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(measured.status().message().find("pattern not found"), std::string::npos) << measured.status();
  // And a bare plate: no spheres at all.
  const std::vector<Eigen::Vector3d> plate = SyntheticPatternCloud(TrueX_SP(), DefaultSpherePattern(), 0.2 * kMm, 9,
                                                                   {}, {0, 1, 2, 3, 4, 5});
  measured = MeasureSpherePatternInCloud(plate, DefaultSpherePattern());
  EXPECT_EQ(measured.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(measured.status().message().find("0 spheres found"), std::string::npos) << measured.status();
}

}  // namespace
}  // namespace binpick
