#pragma once
/// The initial guess for the next frame: the last inter-frame motion,
/// extrapolated only along the directions its frame's data pinned down.
///
/// A constant-velocity guess repeats whatever the last frame's tracking got
/// wrong. Along a direction the data barely hold (the camera facing one
/// plane: ICP leaves the translations along it free) the tracker cannot undo
/// that error, the next estimate keeps it, and the guess runs away. So the
/// motion's twist xi (a left increment, in the tracker's world coordinates)
/// is shrunk by the tracker's information A, as the mean of a Gaussian whose
/// prior holds the motion at zero with information L:
///   xi' = (A + L)^-1 A xi,   L = eps diag(tr(A_tt)/3 I, tr(A_rr)/3 I),
/// so directions much weaker than the average of their block are not
/// extrapolated, and well-held ones are, almost unchanged (1 / (1 + eps)
/// for a direction of average strength).
#include "instamap/core/se3.hpp"

namespace instamap::tracking {

/// The camera-frame motion M such that next * M is the guess for the frame
/// after `next` (previous: the pose before it; information: the tracker's
/// sum w J^T J at `next`, twist order translation, rotation). eps = 0 gives
/// the plain constant velocity previous^-1 next.
Pose dampedMotion(const Pose& previous, const Pose& next, const Matrix6d& information, double eps);

}  // namespace instamap::tracking
