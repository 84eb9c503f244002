#include "engine/calibration/hand_eye_calibration.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "engine/calibration/rigid_point_fit.h"

namespace binpick {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = M_PI / 180.0;

double AngleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double rx, double ry, double rz) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = t;
  return X;
}

// Pose of a frame at `eye` whose +z looks at `target`, rolled by `roll` about that axis.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << x, y, z;
  X.linear() = X.linear() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = eye;
  return X;
}

// The sphere-centre layout of the documented pattern (metres).
const std::vector<Eigen::Vector3d>& PatternCentres() {
  static const std::vector<Eigen::Vector3d> p_PC = {{0, 0, 0},       {0.54, 0, 0},    {0, 0.34, 0},
                                                    {0.14, 0.08, 0}, {0.25, 0.34, 0}, {0.37, 0.31, 0}};
  return p_PC;
}

// X_SP as the sensor measures it: the pattern's sphere centres with 0.05 mm noise per axis (what the known-radius
// sphere fit gives from a cloud with 0.2 mm point noise: worst centre error < 0.1 mm in pattern_calibration_test),
// solved by least squares.
Eigen::Isometry3d MeasurePattern(const Eigen::Isometry3d& X_SP, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 0.05 * kMm);
  std::vector<Eigen::Vector3d> p_S;
  for (const auto& p : PatternCentres()) p_S.push_back(X_SP * p + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  return KabschRigidFit(PatternCentres(), p_S);
}

// The flange pose the robot reports: 0.1 mm per axis, and 0.1 mm over a 0.5 m lever (2e-4 rad) per axis.
Eigen::Isometry3d RobotReports(const Eigen::Isometry3d& X_WE, std::mt19937& rng) {
  std::normal_distribution<double> nt(0.0, 0.1 * kMm), nr(0.0, 0.1 * kMm / 0.5);
  Eigen::Isometry3d reported = X_WE;
  reported.translation() += Eigen::Vector3d(nt(rng), nt(rng), nt(rng));
  reported.linear() = Pose(Eigen::Vector3d::Zero(), nr(rng), nr(rng), nr(rng)).linear() * X_WE.linear();
  return reported;
}

const Eigen::Isometry3d kX_ES = Pose({0.04, -0.03, 0.11}, 0.15, -0.1, M_PI / 2);  // sensor on the flange
const Eigen::Isometry3d kX_WP = Pose({0.6, -0.25, 0.0}, 0, 0, 0.3);                // pattern on the table

// Eye-in-hand stations: the sensor looks at the pattern centre from 0.45-0.6 m, from directions up to ~45 deg
// off vertical, with rolls up to +-90 deg (hand-eye needs large rotations between stations).
std::vector<HandEyeSample> EyeInHandSamples(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d centre = kX_WP * Eigen::Vector3d(0.27, 0.17, 0.0);
  std::vector<HandEyeSample> samples;
  for (int i = 0; i < n; ++i) {
    const double tilt = 0.8 * std::sqrt(std::abs(u(rng))), azimuth = M_PI * u(rng), range = 0.52 + 0.07 * u(rng);
    const Eigen::Vector3d eye =
        centre + range * Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth),
                                         std::cos(tilt));
    const Eigen::Isometry3d X_WS = LookAt(eye, centre + Eigen::Vector3d(0.03 * u(rng), 0.03 * u(rng), 0), 1.5 * u(rng));
    const Eigen::Isometry3d X_WE = X_WS * kX_ES.inverse();
    samples.push_back({RobotReports(X_WE, rng), MeasurePattern(X_WS.inverse() * kX_WP, rng)});
  }
  return samples;
}

TEST(HandEyeCalibration, ComparesMethodsAndDefaultIsAmongTheMostAccurate) {
  const HandEyeParams defaults;
  double default_err = 0.0, best_err = 1e9;
  for (HandEyeMethod m : {HandEyeMethod::kTsai, HandEyeMethod::kPark, HandEyeMethod::kHoraud, HandEyeMethod::kAndreff,
                          HandEyeMethod::kDaniilidis, HandEyeMethod::kShah, HandEyeMethod::kLi}) {
    HandEyeParams params;
    params.method = m;
    double worst_t = 0.0, worst_r = 0.0, worst_spread = 0.0, sum_t = 0.0;
    int failures = 0;
    constexpr int kSets = 5;
    for (uint32_t seed = 1; seed <= kSets; ++seed) {
      absl::StatusOr<EyeInHandCalibration> cal = CalibrateEyeInHand(EyeInHandSamples(20, seed), params);
      if (!cal.ok()) {
        ++failures;
        continue;
      }
      const double t = (cal->X_ES.translation() - kX_ES.translation()).norm();
      worst_t = std::max(worst_t, t);
      sum_t += t;
      worst_r = std::max(worst_r, AngleBetween(cal->X_ES, kX_ES));
      worst_spread = std::max(worst_spread, cal->quality.shuffle_spread_translation_m);
    }
    std::printf("[ figures  ] hand-eye %-10s over %d station sets: X_ES error mean %.3f mm, worst %.3f mm / %.4f "
                "deg; shuffle spread worst %.4f mm; failures %d\n",
                HandEyeMethodName(m).c_str(), kSets, sum_t / kSets / kMm, worst_t / kMm, worst_r / kDeg,
                worst_spread / kMm, failures);
    const double score = failures > 0 ? 1e9 : worst_t;
    best_err = std::min(best_err, score);
    if (m == defaults.method) default_err = score;
  }
  EXPECT_LE(default_err, best_err * 1.1);  // the default is (within 10 %) the most accurate on every set
}

TEST(HandEyeCalibration, EyeInHandWithinHalfMillimetreAndStableUnderShuffling) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const std::vector<HandEyeSample> samples = EyeInHandSamples(20, seed);
    absl::StatusOr<EyeInHandCalibration> cal = CalibrateEyeInHand(samples);
    ASSERT_TRUE(cal.ok()) << cal.status();
    EXPECT_LT((cal->X_ES.translation() - kX_ES.translation()).norm(), 0.5 * kMm) << "seed " << seed;
    EXPECT_LT(AngleBetween(cal->X_ES, kX_ES), 0.05 * kDeg) << "seed " << seed;
    EXPECT_LT((cal->X_WP.translation() - kX_WP.translation()).norm(), 0.5 * kMm) << "seed " << seed;
    EXPECT_LT(cal->quality.shuffle_spread_translation_m, 0.1 * kMm) << "seed " << seed;
    EXPECT_EQ(cal->quality.residual_translation_m.size(), samples.size());
    // Residuals reflect the injected noise: non-zero, below a millimetre.
    EXPECT_GT(cal->quality.rms_translation_m, 0.01 * kMm);
    EXPECT_LT(cal->quality.rms_translation_m, 1.0 * kMm);
  }
}

TEST(HandEyeCalibration, EyeToHandRecoversTheFixedSensor) {
  // Sensor fixed 1.2 m above the bin; pattern on the flange; the flange moves the pattern around under it.
  const Eigen::Isometry3d X_WS = Pose({0.8, -0.1, 1.2}, M_PI - 0.08, 0.05, 0.3);
  const Eigen::Isometry3d X_EP = Pose({-0.27, -0.17, 0.05}, 0, 0, 0.2);  // plate bolted below the flange
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<HandEyeSample> samples;
  for (int i = 0; i < 15; ++i) {
    const Eigen::Isometry3d X_WP = Pose({0.8 + 0.15 * u(rng), -0.1 + 0.15 * u(rng), 0.3 + 0.15 * u(rng)},
                                        0.5 * u(rng), 0.5 * u(rng), 1.0 * u(rng));
    const Eigen::Isometry3d X_WE = X_WP * X_EP.inverse();
    samples.push_back({RobotReports(X_WE, rng), MeasurePattern(X_WS.inverse() * X_WP, rng)});
  }
  absl::StatusOr<EyeToHandCalibration> cal = CalibrateEyeToHand(samples);
  ASSERT_TRUE(cal.ok()) << cal.status();
  const double t = (cal->X_WS.translation() - X_WS.translation()).norm(), r = AngleBetween(cal->X_WS, X_WS);
  std::printf("[ figures  ] eye-to-hand (%s): X_WS error %.3f mm %.4f deg, residual RMS %.3f mm, shuffle spread "
              "%.4f mm\n",
              cal->quality.method.c_str(), t / kMm, r / kDeg, cal->quality.rms_translation_m / kMm,
              cal->quality.shuffle_spread_translation_m / kMm);
  EXPECT_LT(t, 0.5 * kMm);
  EXPECT_LT(r, 0.05 * kDeg);
  EXPECT_LT((cal->X_EP.translation() - X_EP.translation()).norm(), 0.5 * kMm);
  EXPECT_LT(cal->quality.shuffle_spread_translation_m, 0.1 * kMm);
}

TEST(HandEyeCalibration, RejectsTooFewSamplesNaNAndPureTranslations) {
  std::vector<HandEyeSample> samples = EyeInHandSamples(15, 5);
  std::vector<HandEyeSample> two(samples.begin(), samples.begin() + 2);
  EXPECT_EQ(CalibrateEyeInHand(two).status().code(), absl::StatusCode::kInvalidArgument);

  std::vector<HandEyeSample> nan = samples;
  nan[3].X_SP.translation().y() = std::numeric_limits<double>::quiet_NaN();
  absl::Status s = CalibrateEyeToHand(nan).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("sample 3"), std::string::npos) << s;

  std::vector<HandEyeSample> translations = samples;
  for (HandEyeSample& translation : translations) {
    translation.X_WE.linear() = samples[0].X_WE.linear();  // the flange never rotates
  }
  s = CalibrateEyeInHand(translations).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("degenerate"), std::string::npos) << s;
}

}  // namespace
}  // namespace binpick
