#pragma once
// Motion primitives of a kinematic state lattice (x, y, heading): short feasible curves from one
// lattice state to another, as the nav2 Smac Planner's lattice files and SBPL's .mprim files hold
// them. A primitive starts at the centre of a cell with heading `heading_angles[start_heading]`
// and ends at the centre of another cell, `end_heading`; its poses are in metres relative to the
// start cell's centre, in the world frame (x right, y up, yaw counter-clockwise from +x), the
// start pose itself not included (Smac's convention).
#include <string>
#include <vector>

namespace rabrl {

struct PrimitivePose {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

struct MotionPrimitive {
  int id = 0;
  int start_heading = 0;  // index into MotionPrimitiveSet::heading_angles
  int end_heading = 0;
  bool left_turn = true;         // Smac: straight primitives count as left turns
  double radius = 0.0;           // metres; 0 for a straight primitive
  double length = 0.0;           // metres along the curve
  double arc_length = 0.0;       // metres
  double straight_length = 0.0;  // metres
  // SBPL's additionalactioncostmult: multiplies the primitive's cost (>= 1; 1 for Smac files).
  double cost_multiplier = 1.0;
  std::vector<PrimitivePose> poses;
  bool is_turn() const { return arc_length > 0.0; }
};

// The lattice: Smac's `lattice_metadata` and `primitives`.
struct MotionPrimitiveSet {
  // "ackermann" (forward arcs and straights, nav2's name for a car), "diff" (plus turns in place)
  // or "omni" (plus sideways moves), as nav2's generator writes it; "sbpl" for a .mprim file.
  std::string motion_model = "ackermann";
  double turning_radius = 0.0;         // metres; 0 when unknown (SBPL)
  double grid_resolution = 0.0;        // metres per cell
  std::vector<double> heading_angles;  // radians in [0, 2 pi), one per heading index
  // rabrl's extension (nav2 ignores it): the primitives may also be driven backwards.
  bool allow_reverse = false;
  std::vector<MotionPrimitive> primitives;
  int num_headings() const { return static_cast<int>(heading_angles.size()); }
};

// Options of GeneratePrimitives (`rabrl primitives`).
struct PrimitiveGeneratorOptions {
  double turning_radius = 1.0;  // metres, the robot's minimum (> 0)
  double resolution = 0.5;      // metres per cell (> 0)
  int num_headings = 16;        // a multiple of 8
  bool allow_reverse = false;
  // Largest heading change of one turning primitive, in heading indices (1 .. N/4).
  int max_heading_change = 2;
  // Pose spacing along a primitive, as a fraction of the resolution: the edge cost integrates the
  // costmap along the polyline through the poses, within (spacing / radius)^2 / 24 of the curve.
  double pose_spacing = 0.25;
};
// Throws Error naming the option when an option is out of range.
void ValidatePrimitiveGeneratorOptions(const PrimitiveGeneratorOptions& options);

// Headings as nav2's generator makes them: the directions from the origin to the cells on the
// boundary of the square of half-side N/8 cells, so that a straight primitive along every heading
// ends exactly on a cell centre. Sorted, in [0, 2 pi); 0 first.
std::vector<double> LatticeHeadings(int num_headings);

// For every heading: a straight primitive to the nearest cell centre along it, and for every
// heading change of 1..max_heading_change indices each way two curves to a cell centre made of
// one circular arc of radius >= turning_radius and one straight segment (arc first or straight
// first, nav2's construction): the shortest, and the tightest (radius nearest turning_radius). The
// first quadrant's set is computed, the others are its rotations by 90 degrees, so the lattice is
// symmetric.
MotionPrimitiveSet GeneratePrimitives(const PrimitiveGeneratorOptions& options);

// Checks a set read from a file or built by hand: headings strictly increasing in [0, 2 pi),
// indices in range, poses finite, every primitive ending on a cell centre (within 1e-3 cells)
// with its end heading (within 1e-3 rad), length >= the poses' polyline. Throws Error naming
// `where` and the primitive.
void ValidatePrimitives(const MotionPrimitiveSet& set, const std::string& where);

}  // namespace rabrl
