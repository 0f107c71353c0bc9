#pragma once
// Shortest forward path of a car with minimum turning radius R between two poses (Dubins 1957):
// the shortest of the six words LSL, RSR, LSR, RSL, RLR, LRL (L, R: arcs of radius R, S: a
// straight segment). The lattice planner's heading-aware heuristic (docs/planning.md).
namespace rabrl {

// Length in the units of the coordinates; yaw in radians. radius > 0.
double DubinsLength(double x0, double y0, double yaw0, double x1, double y1, double yaw1,
                    double radius);

}  // namespace rabrl
