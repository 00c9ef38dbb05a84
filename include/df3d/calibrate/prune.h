// Outlier rejection before bundle adjustment: the epipolar test of the paper.
//
// Two detections of one joint in one frame must lie on each other's epipolar lines. On a ring of
// cameras looking horizontally at the fly the lines are nearly horizontal, so the test holds
// even from a rough calibration: one joint's detections must lie within a few rows of each other.
#pragma once

#include "df3d/calibrate/observations.h"

namespace df3d {

struct EpipolarTestOptions {
  // A pair of detections agrees when each lies within this distance (pixels) of the other's
  // epipolar line under the given calibration.
  double threshold_px = 40.0;
};

// Clears ObservationSet::inlier for each detection that disagrees with more than half of the other
// detections of its track (with only two detections, both when they disagree). Returns how many
// it cleared.
int RejectEpipolarOutliers(const CameraGroup& cameras, const EpipolarTestOptions& options,
                           ObservationSet* set);

// Symmetric epipolar distance (pixels, mean of both directions) between two detections.
double EpipolarDistance(const Triangulator& triangulator, const PointObservation& a,
                        const PointObservation& b);

}  // namespace df3d
