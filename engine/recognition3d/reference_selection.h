#pragma once
// ReferenceSelection: hands out the scene's reference points ("interesting points", best first by PpfVoting's
// heuristic) to the detector's voting rounds, skipping the ones that lie on a surface an accepted instance has
// claimed since, up to max_references in all.
// Ownership: keeps a reference to the order (PpfVoting::reference_order()), which must outlive it.
// Thread-safety: not thread-safe (one search).

#include <cstdint>
#include <vector>

#include "absl/functional/function_ref.h"

namespace binpick {

class ReferenceSelection {
 public:
  // order: scene point indices, best first; at most max_references (>= 0) of them are handed out.
  ReferenceSelection(const std::vector<int32_t>& order, int max_references)
      : order_(order), max_references_(max_references) {}

  // The next reference in order for which claimed(index) is false, counted as handed out; -1 when the order or
  // max_references is exhausted.
  int32_t Next(absl::FunctionRef<bool(int32_t)> claimed);
  // True when Next can hand out no more.
  bool exhausted() const { return next_ >= order_.size() || handed_out_ >= max_references_; }
  // References handed out so far.
  int handed_out() const { return handed_out_; }

 private:
  const std::vector<int32_t>& order_;
  int max_references_;
  size_t next_ = 0;
  int handed_out_ = 0;
};

}  // namespace binpick
