#pragma once
// The gap between two part outlines lying on the belt plane: polygons in W (metres). Used by the conveyor
// renderer to place touching and overlapping pairs and by the 2D evaluation's ground truth. Free functions;
// thread-safe; deterministic.

#include <vector>

#include <opencv2/core.hpp>

namespace binpick {

// True when the two simple polygons (W, metres) share interior: a vertex of one lies strictly inside the other or
// two edges cross.
bool OutlinesOverlap(const std::vector<cv::Point2d>& a_W, const std::vector<cv::Point2d>& b_W);

// The shortest distance between the two outlines (metres); 0 when they overlap.
double OutlineGapM(const std::vector<cv::Point2d>& a_W, const std::vector<cv::Point2d>& b_W);

}  // namespace binpick
