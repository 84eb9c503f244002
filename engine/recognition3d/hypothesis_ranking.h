#pragma once
// HypothesisRanking: of one reference point's accumulator peaks (PpfVoting::Vote gives up to
// voting.peaks_per_reference, by votes), keeps the hypotheses_per_reference that the scene's free space agrees with
// most (QuickInlierFraction at prescore_tolerance_rel of the diameter on about prescore_points predicted-visible
// refine points; ties by votes), each distinct (SameInstancePose) from those ranked above it when
// distinct_hypotheses is set. A flat face gives many near-equal peaks, most of them the part posed with that face
// on another flat region of it: votes cannot rank them, the view can; and near-equal peaks of one pose would fill
// the slots and crowd out a second pose.
// Ownership: keeps references to the model and the range image (both must outlive it). Thread-safety: not
// thread-safe (reuses buffers).

#include <cstddef>
#include <utility>
#include <vector>

#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/same_instance_pose.h"

namespace binpick {

class HypothesisRanking {
 public:
  HypothesisRanking(const PartModel& model, const SceneRangeImage& range, const DetectionParams& params,
                    const SameInstancePose& same);

  // pool[begin, end) are one reference's hypotheses in vote order. When there are more than
  // hypotheses_per_reference, replaces them by the best-ranked ones, kept in their vote order.
  void KeepBest(size_t begin, std::vector<PoseHypothesis>* pool);

 private:
  const PartModel& model_;
  const SceneRangeImage& range_;
  SameInstancePose same_;
  int keep_;        // hypotheses_per_reference
  bool distinct_;   // distinct_hypotheses
  float tolerance_m_;
  int stride_;
  std::vector<std::pair<double, size_t>> prescored_;
  std::vector<size_t> kept_;
};

}  // namespace binpick
