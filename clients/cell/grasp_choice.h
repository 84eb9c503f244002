#pragma once
// Which grasp of a PlanPicks reply the cell takes next (seed 000's "choose" step on the robot side; the server
// ranked the grasps). Stateless.

#include <vector>

#include "binpick/v1/picks.pb.h"

namespace binpick::cell {

// The next grasp of `reply` after this scan's grasps on `picked_detections`: the first in the reply's order (rank
// order) whose detection is not picked yet and whose independent_of_detections lists every picked detection (the
// server's word that removing those parts leaves it valid). With nothing picked, the reply's first grasp; nullptr
// when none qualifies. Grasps in `skipped` (pointers into `reply`: refused by the move check) are passed over.
// Points into `reply`.
const binpick::v1::Grasp* NextIndependentGrasp(const binpick::v1::PlanPicksResponse& reply,
                                               const std::vector<int>& picked_detections,
                                               const std::vector<const binpick::v1::Grasp*>& skipped = {});

}  // namespace binpick::cell
