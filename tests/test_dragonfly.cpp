// The MIMD model on SimGrid's DRAGONFLY cluster (platforms/dragonfly-*.xml):
// the loader's checks of the shape, and the variants on it.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "errors.hpp"
#include "harness.hpp"
#include "network_shapes.hpp"
#include "render.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

std::string platform(const std::string& name) { return test::source_path("platforms/" + name + ".xml"); }

// The load error of dragonfly-16 with one text replaced ("" if it loads).
std::string error_with(const std::string& from, const std::string& to, const std::string& name) {
  std::string text = test::read_text(platform("dragonfly-16"));
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  const std::string path = test::temp_dir("dragonfly-" + name) + "/p.xml";
  test::write_text(path, text);
  try {
    PlatformSpec::load(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

json render_json(const std::string& variant) {
  return json::parse(test::run_isolated([=] {
    Simulation sim(platform("dragonfly-16"));
    RenderRequest req;
    req.scene.volume_source = "box64";
    req.scene.view_deg = {30, 20, 0};
    req.variant = variant;
    RenderOutcome out = render(sim, req);
    json img = json::array();
    for (uint32_t y = 0; y < out.image.height(); ++y)
      for (uint32_t x = 0; x < out.image.width(); ++x)
        img.push_back(out.image.c(x, y));
    out.report["pixels"] = img;
    return out.report.dump();
  }));
}

} // namespace

TEST(DragonflyPlatform, LoadsTheShippedFiles) {
  const PlatformSpec s = PlatformSpec::load(platform("dragonfly-256"));
  EXPECT_TRUE(s.mimd());
  EXPECT_TRUE(s.dragonfly());
  EXPECT_FALSE(s.torus());
  EXPECT_FALSE(s.fat_tree());
  EXPECT_EQ(s.dragonfly_shape(), (std::array<uint32_t, 4>{4, 4, 4, 4}));
  EXPECT_EQ(s.network().id, "dragonfly");
  EXPECT_EQ(s.network().count, 256u);
  EXPECT_EQ(s.network().bw_Bps, 25e9);
  EXPECT_EQ(PlatformSpec::load(platform("dragonfly-16")).network().count, 16u);
}

TEST(DragonflyPlatform, ParsesSimGridsShape) {
  EXPECT_EQ(parse_dragonfly_shape("3,4;4,3;5,1;2"), (std::array<uint32_t, 4>{3, 4, 5, 2}));
  for (const char* bad : {"3,4;4,3;5,1", "3,4;4,3;5;2", "3,4;4,3;5,1;2,2", "0,1;1,1;1,1;1", "a,1;1,1;1,1;1",
                          "3,4;4,3;5,1;", "2000,1;1,1;1,1;1"})
    EXPECT_FALSE(parse_dragonfly_shape(bad)) << bad;
}

TEST(DragonflyPlatform, RefusesWhatSimGridCannotRoute) {
  // More groups than routers per chassis: SimGrid 3.32 crashes routing it.
  std::string e = error_with("2,1;2,1;2,1;2", "3,1;2,1;2,1;2", "groups");
  EXPECT_NE(e.find("more groups than routers per chassis"), std::string::npos) << e;
  e = error_with("2,1;2,1;2,1;2", "2,1;2,1;2,1", "malformed");
  EXPECT_NE(e.find("is not GROUPS,LINKS;CHASSIS,LINKS;ROUTERS,LINKS;NODES"), std::string::npos) << e;
  e = error_with("topology=\"DRAGONFLY\"", "topology=\"TORUS\"", "cluster");
  EXPECT_NE(e.find("topology must be DRAGONFLY"), std::string::npos) << e;
  e = error_with("<prop id=\"dragonfly_parameters\" value=\"2,1;2,1;2,1;2\"/>", "", "missing");
  EXPECT_NE(e.find("has network_topology dragonfly but lacks the property 'dragonfly_parameters'"), std::string::npos)
      << e;
}

TEST(DragonflyRender, Variant0AndDynamicMatchTheRayCaster) {
  const json v0 = render_json("0");
  // The same bound as on the torus (float samples, double ray caster).
  EXPECT_LE(v0["image"]["max_abs_diff_float_vs_reference"].get<double>(), 1e-6);
  EXPECT_EQ(v0["platform"]["model"], "mimd");
  EXPECT_EQ(v0["network"]["sample_records"].get<uint64_t>(), 262144u);
  EXPECT_GT(v0["time_s"]["total"].get<double>(), 0);
  const json v4 = render_json("4"), dyn = render_json("dynamic");
  // Stealing moves nodes, not the image: the octree variants agree to the bit.
  double d = 0;
  for (size_t i = 0; i < v4["pixels"].size(); ++i)
    d = std::max(d, std::fabs(v4["pixels"][i].get<double>() - dyn["pixels"][i].get<double>()));
  EXPECT_EQ(d, 0.0);
  EXPECT_EQ(dyn["nodes"]["total"], v4["nodes"]["total"]);
}
