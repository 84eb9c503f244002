#include "clients/cell/line_pose_reply.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace binpick::cell {
namespace {

constexpr double kMaxPositionMm = 1e5;  // 100 m: beyond any robot's reach, still far from overflow
constexpr size_t kMaxNumberChars = 32;

// True when `s` is [+-]digits[.digits][(e|E)[+-]digits] with at least one digit before the exponent.
bool IsPlainDecimal(absl::string_view s) {
  size_t i = 0;
  const auto digits = [&] {
    const size_t from = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    return i - from;
  };
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  size_t mantissa = digits();
  if (i < s.size() && s[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  return i == s.size();
}

absl::StatusOr<double> ParseField(absl::string_view field, int index) {
  if (field.empty() || field.size() > kMaxNumberChars || !IsPlainDecimal(field)) {
    return absl::InvalidArgumentError(absl::StrCat("pose reply field ", index + 1, " '",
                                                   field.substr(0, kMaxNumberChars), "' is not a plain number"));
  }
  const std::string text(field);
  const double value = std::strtod(text.c_str(), nullptr);
  if (!std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat("pose reply field ", index + 1, " is out of range"));
  }
  return value;
}

int RotationFieldCount(RotationConvention convention) {
  return convention == RotationConvention::kAbbQuaternion ? 4 : 3;
}

// R_WE from the rotation fields; InvalidArgument for angles beyond two turns or an abb quaternion off unit norm.
absl::StatusOr<Eigen::Matrix3d> RotationFromFields(const std::vector<double>& r, RotationConvention convention) {
  if (convention == RotationConvention::kAbbQuaternion) {
    const double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    if (std::abs(norm - 1.0) > 1e-3) {
      return absl::InvalidArgumentError(absl::StrCat("pose reply quaternion has norm ", norm, " (must be 1 +- 1e-3)"));
    }
    return FromAbbQuaternion({r[0], r[1], r[2], r[3]});
  }
  const double limit = convention == RotationConvention::kUrRotationVector ? 4 * M_PI : 720.0;
  for (double v : r) {
    if (std::abs(v) > limit) return absl::InvalidArgumentError(absl::StrCat("pose reply angle ", v, " out of range"));
  }
  switch (convention) {
    case RotationConvention::kUrRotationVector: return FromUrRotationVector({r[0], r[1], r[2]});
    case RotationConvention::kKukaAbc: return FromKukaAbc({r[0], r[1], r[2]});
    case RotationConvention::kFanucWpr: return FromFanucWpr({r[0], r[1], r[2]});
    default: return FromMitsubishiAbc({r[0], r[1], r[2]});
  }
}

}  // namespace

absl::StatusOr<Eigen::Isometry3d> ParseLinePoseReply(absl::string_view line, absl::string_view prefix,
                                                     RotationConvention convention) {
  absl::string_view rest = absl::StripTrailingAsciiWhitespace(line);
  if (!absl::ConsumePrefix(&rest, prefix) || !absl::ConsumePrefix(&rest, " ")) {
    return absl::InvalidArgumentError(absl::StrCat("pose reply must start with '", prefix, " '"));
  }
  const std::vector<absl::string_view> fields = absl::StrSplit(rest, ',');
  const int expected = 3 + RotationFieldCount(convention);
  if (static_cast<int>(fields.size()) != expected) {
    return absl::InvalidArgumentError(absl::StrCat("pose reply has ", fields.size(), " fields, expected ", expected,
                                                   " (x_mm,y_mm,z_mm and the rotation)"));
  }
  std::vector<double> values;
  for (int i = 0; i < expected; ++i) {
    absl::StatusOr<double> v = ParseField(fields[i], i);
    if (!v.ok()) return v.status();
    values.push_back(*v);
  }
  for (int i = 0; i < 3; ++i) {
    if (std::abs(values[i]) > kMaxPositionMm) {
      return absl::InvalidArgumentError(absl::StrCat("pose reply position ", values[i], " mm is out of range"));
    }
  }
  absl::StatusOr<Eigen::Matrix3d> R_WE =
      RotationFromFields(std::vector<double>(values.begin() + 3, values.end()), convention);
  if (!R_WE.ok()) return R_WE.status();
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
  X_WE.linear() = *R_WE;
  X_WE.translation() = 1e-3 * Eigen::Vector3d(values[0], values[1], values[2]);
  return X_WE;
}

}  // namespace binpick::cell
