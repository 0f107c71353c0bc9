// Motion primitives: the generator's geometry, the Smac JSON and SBPL .mprim readers, the writer's
// round trip and the errors on bad files.
#include "rabrl/motion_primitives.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Data(const std::string& name) { return std::string(RABRL_DATA_DIR) + "/" + name; }

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(MotionPrimitives, HeadingsAreNav2s) {
  // nav2's 16 headings: atan2 of the boundary cells of the square of half-side 2.
  const auto h = LatticeHeadings(16);
  ASSERT_EQ(h.size(), 16u);
  EXPECT_DOUBLE_EQ(h[0], 0.0);
  EXPECT_NEAR(h[1], std::atan(0.5), 1e-15);
  EXPECT_NEAR(h[2], kPi / 4, 1e-15);
  EXPECT_NEAR(h[3], std::atan(2.0), 1e-15);
  EXPECT_NEAR(h[4], kPi / 2, 1e-15);
  EXPECT_NEAR(h[8], kPi, 1e-15);
  const auto nav2 = io::ReadPrimitives(Data("lattice/nav2_ackermann_5cm_0.5m.json"));
  ASSERT_EQ(nav2.num_headings(), 16);
  for (int k = 0; k < 16; ++k) EXPECT_NEAR(h[k], nav2.heading_angles[k], 1e-12) << k;
}

// Every generated primitive: its poses follow the stated geometry (arc of the stated radius >= R
// plus a straight), its length is the polyline's (to the chord error), it ends on a cell centre
// with its end heading, and its yaw is the direction of travel along the way.
TEST(MotionPrimitives, GeneratedCurvesHaveTheirGeometry) {
  PrimitiveGeneratorOptions o;
  o.turning_radius = 1.0;
  o.resolution = 0.1;
  o.num_headings = 16;
  o.max_heading_change = 2;
  const MotionPrimitiveSet set = GeneratePrimitives(o);
  ValidatePrimitives(set, "generated");
  EXPECT_EQ(set.motion_model, "ackermann");
  std::vector<int> per_heading(16, 0);
  for (const MotionPrimitive& p : set.primitives) {
    ++per_heading[p.start_heading];
    if (p.is_turn()) {
      EXPECT_GE(p.radius, o.turning_radius * (1 - 1e-9)) << p.id;
    }
    EXPECT_NEAR(p.length, p.arc_length + p.straight_length, 1e-12);
    double poly = 0, px = 0, py = 0, prev_yaw = set.heading_angles[p.start_heading];
    for (const PrimitivePose& q : p.poses) {
      const double seg = std::hypot(q.x - px, q.y - py);
      poly += seg;
      // The chord's direction is within half the heading change of the yaws at its ends.
      const double dir = std::atan2(q.y - py, q.x - px);
      EXPECT_LT(std::abs(std::remainder(dir - prev_yaw, 2 * kPi)), 0.5) << p.id;
      px = q.x;
      py = q.y;
      prev_yaw = q.yaw;
    }
    EXPECT_LE(poly, p.length + 1e-12) << p.id;
    EXPECT_GT(poly, p.length * (1 - 1e-3)) << p.id;
    const PrimitivePose& e = p.poses.back();
    EXPECT_NEAR(e.x / o.resolution, std::round(e.x / o.resolution), 1e-9);
    EXPECT_NEAR(e.y / o.resolution, std::round(e.y / o.resolution), 1e-9);
    EXPECT_DOUBLE_EQ(e.yaw, set.heading_angles[p.end_heading]);
  }
  // Symmetric: as many primitives from every heading (a straight and two turns each way, or
  // one where the shortest is also the tightest).
  for (int k = 0; k < 16; ++k) EXPECT_EQ(per_heading[k], per_heading[(k + 4) % 16]) << k;
}

TEST(MotionPrimitives, WrittenJsonRoundTripsAndHasSmacsSchema) {
  PrimitiveGeneratorOptions o;
  o.turning_radius = 0.5;
  o.resolution = 0.05;
  o.allow_reverse = true;
  const MotionPrimitiveSet set = GeneratePrimitives(o);
  const std::string dir = test::TempDir("prims");
  io::WritePrimitives(dir + "/p.json", set);
  const MotionPrimitiveSet back = io::ReadPrimitives(dir + "/p.json");
  EXPECT_EQ(back.motion_model, set.motion_model);
  EXPECT_EQ(back.allow_reverse, true);
  EXPECT_EQ(back.heading_angles, set.heading_angles);
  ASSERT_EQ(back.primitives.size(), set.primitives.size());
  for (std::size_t k = 0; k < set.primitives.size(); ++k) {
    const auto &a = set.primitives[k], &b = back.primitives[k];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.start_heading, b.start_heading);
    EXPECT_EQ(a.end_heading, b.end_heading);
    EXPECT_EQ(a.left_turn, b.left_turn);
    EXPECT_EQ(a.length, b.length);
    ASSERT_EQ(a.poses.size(), b.poses.size());
    for (std::size_t i = 0; i < a.poses.size(); ++i) {
      EXPECT_EQ(a.poses[i].x, b.poses[i].x);
      EXPECT_EQ(a.poses[i].yaw, b.poses[i].yaw);
    }
  }
  // The keys and types nav2's parser reads (nav2_smac_planner utils.hpp fromJsonToMetaData and
  // fromJsonToMotionPrimitive), checked on the raw JSON.
  std::ifstream in(dir + "/p.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j["lattice_metadata"].is_object());
  const auto& m = j["lattice_metadata"];
  EXPECT_TRUE(m["turning_radius"].is_number());
  EXPECT_TRUE(m["grid_resolution"].is_number());
  EXPECT_TRUE(m["num_of_headings"].is_number_integer());
  EXPECT_TRUE(m["heading_angles"].is_array());
  EXPECT_EQ(m["number_of_trajectories"].get<std::size_t>(), set.primitives.size());
  EXPECT_EQ(m["motion_model"], "ackermann");
  EXPECT_TRUE(j["date_generated"].is_string());
  for (const auto& p : j["primitives"]) {
    for (const char* key : {"trajectory_id", "start_angle_index", "end_angle_index"})
      EXPECT_TRUE(p[key].is_number_integer()) << key;
    for (const char* key :
         {"trajectory_radius", "trajectory_length", "arc_length", "straight_length"})
      EXPECT_TRUE(p[key].is_number()) << key;
    EXPECT_TRUE(p["left_turn"].is_boolean());
    ASSERT_TRUE(p["poses"].is_array());
    for (const auto& q : p["poses"]) EXPECT_EQ(q.size(), 3u);
  }
  // Same options, same bytes (the date pinned).
  setenv("SOURCE_DATE_EPOCH", "1700000000", 1);
  io::WritePrimitives(dir + "/a.json", GeneratePrimitives(o));
  io::WritePrimitives(dir + "/b.json", GeneratePrimitives(o));
  unsetenv("SOURCE_DATE_EPOCH");
  std::ifstream fa(dir + "/a.json"), fb(dir + "/b.json");
  const std::string sa((std::istreambuf_iterator<char>(fa)), {}),
      sb((std::istreambuf_iterator<char>(fb)), {});
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa.find("\"date_generated\": \"2023-11-14\""), std::string::npos);
}

TEST(MotionPrimitives, ReadsNav2sSampleFile) {
  const auto set = io::ReadPrimitives(Data("lattice/nav2_ackermann_5cm_0.5m.json"));
  EXPECT_EQ(set.motion_model, "ackermann");
  EXPECT_DOUBLE_EQ(set.turning_radius, 0.5);
  EXPECT_DOUBLE_EQ(set.grid_resolution, 0.05);
  EXPECT_EQ(set.primitives.size(), 72u);
  const auto& p = set.primitives[0];  // the file's first: heading 0 to 13, a right turn
  EXPECT_EQ(p.start_heading, 0);
  EXPECT_EQ(p.end_heading, 13);
  EXPECT_FALSE(p.left_turn);
  EXPECT_DOUBLE_EQ(p.radius, 0.52586);
  EXPECT_DOUBLE_EQ(p.poses[0].x, 0.04981);
}

TEST(MotionPrimitives, ReadsSbplMprim) {
  const auto set = io::ReadPrimitives(Data("lattice/sbpl_unicycle_noturninplace.mprim"));
  EXPECT_EQ(set.motion_model, "sbpl");
  EXPECT_DOUBLE_EQ(set.grid_resolution, 0.025);
  ASSERT_EQ(set.num_headings(), 16);
  EXPECT_NEAR(set.heading_angles[1], 2 * kPi / 16, 1e-15);
  ASSERT_EQ(set.primitives.size(), 80u);
  // primID 3 of angle 0: endpose_c 8 1 1, cost multiplier 2, 10 poses of which the first is the
  // start (dropped).
  const auto& p = set.primitives[3];
  EXPECT_EQ(p.start_heading, 0);
  EXPECT_EQ(p.end_heading, 1);
  EXPECT_EQ(p.cost_multiplier, 2.0);
  ASSERT_EQ(p.poses.size(), 9u);
  EXPECT_DOUBLE_EQ(p.poses.back().x, 8 * 0.025);
  EXPECT_DOUBLE_EQ(p.poses.back().y, 1 * 0.025);
  EXPECT_TRUE(p.is_turn());
  // Its backwards primitive (primID 2: endpose_c -1 0 0, multiplier 5).
  EXPECT_DOUBLE_EQ(set.primitives[2].poses.back().x, -0.025);
  EXPECT_EQ(set.primitives[2].cost_multiplier, 5.0);
}

TEST(MotionPrimitives, BadFilesGiveOneClearError) {
  const std::string dir = test::TempDir("badprims");
  auto error_of = [&](const std::string& name, const std::string& text) {
    WriteFile(dir + "/" + name, text);
    return test::ErrorOf([&] { io::ReadPrimitives(dir + "/" + name); });
  };
  const std::string meta =
      R"("lattice_metadata": {"motion_model": "ackermann", "turning_radius": 0.5,
      "grid_resolution": 0.05, "num_of_headings": 2, "heading_angles": [0.0, 3.14159],
      "number_of_trajectories": 1})";
  auto prim = [](const std::string& poses, int end = 0) {
    return R"("primitives": [{"trajectory_id": 0, "start_angle_index": 0, "end_angle_index": )" +
           std::to_string(end) +
           R"(, "left_turn": true, "trajectory_radius": 0, "trajectory_length": 0.05,
           "arc_length": 0, "straight_length": 0.05, "poses": )" +
           poses + "}]";
  };
  EXPECT_EQ(error_of("ok.json", "{" + meta + "," + prim("[[0.05, 0, 0]]") + "}"), "");
  EXPECT_NE(error_of("a.json", "{" + meta + "," + prim("[[0.07, 0, 0]]") + "}")
                .find("a.json: primitive 0: ends at"),
            std::string::npos);
  EXPECT_NE(error_of("b.json", "{" + meta + "," + prim("[[0.05, 0, 0]]", 5) + "}")
                .find("b.json: primitive 0: heading index out of range"),
            std::string::npos);
  EXPECT_NE(error_of("c.json", "{" + meta + "}").find("c.json: no 'primitives' array"),
            std::string::npos);
  EXPECT_NE(
      error_of("d.json", "{\"lattice_metadata\": {}}").find("d.json: lattice_metadata: missing"),
      std::string::npos);
  EXPECT_NE(error_of("e.json", "{" + meta).find("e.json: not valid JSON"), std::string::npos);
  EXPECT_NE(error_of("f.json", "{" + meta + "," + prim("[[0.05, 0]]") + "}").find("[x, y, yaw]"),
            std::string::npos);
  EXPECT_NE(error_of("g.txt", "hello").find("neither a Smac lattice JSON file nor an SBPL"),
            std::string::npos);
  const std::string mprim =
      "resolution_m: 0.1\nnumberofangles: 4\ntotalnumberofprimitives: 1\nprimID: 0\n"
      "startangle_c: 0\nendpose_c: 1 0 0\nadditionalactioncostmult: 1\nintermediateposes: 2\n"
      "0 0 0\n0.1 0 0\n";
  EXPECT_EQ(error_of("ok.mprim", mprim), "");
  std::string bad = mprim;
  bad.replace(bad.find("0.1 0 0"), 7, "0.3 0 0");
  EXPECT_NE(error_of("h.mprim", bad).find("h.mprim:10: the last pose is not at endpose_c"),
            std::string::npos);
  EXPECT_NE(error_of("i.mprim", mprim.substr(0, 60)).find("i.mprim: ends early"),
            std::string::npos);
  bad = mprim;
  bad.replace(bad.find("startangle_c: 0"), 15, "startangle_c: 7");
  EXPECT_NE(error_of("j.mprim", bad).find("startangle_c out of range"), std::string::npos);
  bad = mprim;
  bad.replace(bad.find("0.1 0 0"), 7, "nan 0 0");
  EXPECT_NE(error_of("k.mprim", bad).find("is not a finite number"), std::string::npos);
}

TEST(MotionPrimitives, GeneratorOptionsAreValidated) {
  PrimitiveGeneratorOptions o;
  o.num_headings = 12;
  EXPECT_NE(test::ErrorOf([&] { GeneratePrimitives(o); }).find("--headings"), std::string::npos);
  o = {};
  o.turning_radius = -1;
  EXPECT_NE(test::ErrorOf([&] { GeneratePrimitives(o); }).find("--turning-radius"),
            std::string::npos);
  o = {};
  o.max_heading_change = 5;
  EXPECT_NE(test::ErrorOf([&] { GeneratePrimitives(o); }).find("--max-heading-change"),
            std::string::npos);
}

}  // namespace
}  // namespace rabrl
