#pragma once
// Shortest path of a car with minimum turning radius R that may drive forwards and backwards
// (cusps free) between two poses (Reeds and Shepp 1990): arcs of radius R and straight
// segments, in one of the sufficient families C|C|C, CC|C, C|CC, CSC, CC_u|C_uC, C|C_uC_u|C,
// C|C_pi/2 SC, CSC_pi/2|C and C|C_pi/2 SC_pi/2|C. The lattice planner's heuristic when it may
// reverse (docs/planning.md).
namespace rabrl {

// Length in the units of the coordinates; yaw in radians. radius > 0. Exact to about 1e-9 R;
// where two turning circles of the two poses coincide (or nearly), a lower bound within 1e-5 R.
double ReedsSheppLength(double x0, double y0, double yaw0, double x1, double y1, double yaw1,
                        double radius);

}  // namespace rabrl
