#pragma once
// Failure memory: a grasp a cell just reported as failed (ReportPickOutcome) is not offered again at the same
// place for a while: the scene is most likely the same, and so would be the outcome. A failure matches a
// candidate grasp when the part and the grasp point are the same and the reported TCP position is within
// kFailureRadiusM of the candidate's. The caller fetches the cell's failures of the last kFailureMemoryUs.
// Free functions on value types; thread-safe.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace binpick {

// How long a failure is remembered (the window of failures the caller passes), microseconds.
inline constexpr int64_t kFailureMemoryUs = 10 * 60 * 1'000'000ll;
// How close (TCP positions, metres) a candidate must come to a failed grasp to be refused.
inline constexpr double kFailureRadiusM = 0.010;

// A failed grasp a cell reported.
struct RecentFailure {
  std::string part;            // "parts/{part}"
  std::string grasp_point;     // the grasp point's name
  Eigen::Vector3d p_WT = Eigen::Vector3d::Zero();  // where the TCP went, W (metres)
  int64_t time_us = 0;         // when it was reported, Unix epoch microseconds
  std::string reason;          // what the cell saw ("empty gripper", ...)
};

// The first of `failures` (in their order, newest first as the store gives them) that matches a grasp of `part`
// at `grasp_point` with its TCP at p_WT; null when none does.
const RecentFailure* FindRecentFailure(const std::vector<RecentFailure>& failures, const std::string& part,
                                       const std::string& grasp_point, const Eigen::Vector3d& p_WT);

}  // namespace binpick
