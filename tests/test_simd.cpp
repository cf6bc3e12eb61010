// The SIMD octree program against its pure parts: the PE memory check
// before the rotation, and the balancing plans (core/balance_plan.hpp) as
// the machine carries them out.
#include <algorithm>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>

#include "balance_plan.hpp"
#include "classify.hpp"
#include "errors.hpp"
#include "harness.hpp"
#include "layout.hpp"
#include "machine_kernels.hpp"
#include "render.hpp"
#include "simulation.hpp"
#include "topology.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

// Renders box64 with `variant` on `platform`; returns the report's memory,
// times and balancing, or the error and the simulated time it came at.
json render_box(const std::string& platform, const std::string& variant, const std::string& filter = "trilinear") {
  return json::parse(test::run_isolated([&] {
    Simulation sim(platform);
    RenderRequest req;
    req.scene.volume_source = "box64";
    set_setting(req.scene.render, "filter", filter);
    req.scene.view_deg = {30, 20, 0};
    req.variant = variant;
    req.compare_with_raycaster = false;
    json j;
    try {
      const json rep = render(sim, req).report;
      j["used"] = rep["memory"]["pe_bytes_used"];
      j["before_rotation_s"] =
          rep["time_s"]["preprocessing"].get<double>() + rep["time_s"]["load_balancing"].get<double>();
      j["nodes_per_pe"] = rep.value("nodes_per_pe", json()); // octree variants only
      j["load_balancing"] = rep.value("load_balancing", json());
    } catch (const InputError& e) {
      j["error"] = e.what();
      j["refused_at_s"] = sim.machine().now_s();
    }
    return j.dump();
  }));
}

// A copy of the MP-2 platform with less PE memory.
std::string mp2_with_memory(uint64_t bytes) {
  std::string xml = test::read_text(test::source_path("platforms/mp2-4096.xml"));
  const std::string prop = "<prop id=\"pe_memory_bytes\" value=\"65536\"/>";
  const size_t at = xml.find(prop);
  if (at == std::string::npos)
    throw std::runtime_error("mp2-4096.xml: no pe_memory_bytes of 65536");
  xml.replace(at, prop.size(), "<prop id=\"pe_memory_bytes\" value=\"" + std::to_string(bytes) + "\"/>");
  const std::string file = test::temp_dir("simd-memory-" + std::to_string(bytes)) + "/mp2-small.xml";
  test::write_text(file, xml);
  return file;
}

} // namespace

// Property: a frame that does not fit in PE memory is refused before its
// rotation is simulated (at the end of pre-processing and static
// balancing), naming the bytes the whole frame needs: the same number a
// frame that fits reports. With dynamic balancing that number counts the
// nodes that arrive during the frame (box64: 396 octree bytes on the
// fullest PE, where the nodes held before the frame take at most 198).
TEST(SimdMemory, OverMemoryFrameRefusedBeforeTheRotation) {
  for (const std::string v : {"3", "dynamic", "precomposite-dynamic"}) {
    const json fits = render_box(test::source_path("platforms/mp2-4096.xml"), v);
    ASSERT_FALSE(fits.contains("error")) << v << ": " << fits.dump();
    const uint64_t used = fits["used"].get<uint64_t>();
    const json refused = render_box(mp2_with_memory(used - 1), v);
    ASSERT_TRUE(refused.contains("error")) << v << ": " << refused.dump();
    const std::string msg = refused["error"].get<std::string>();
    const std::string what = (v == "precomposite-dynamic" ? "variant dynamic with pre-compositing" : "variant " + v) +
                             " (trilinear filter, halo 3)";
    EXPECT_EQ(msg.rfind(what + " needs " + std::to_string(used) + " bytes on its fullest PE", 0), 0u) << msg;
    EXPECT_NE(msg.find("gives pe_memory_bytes = " + std::to_string(used - 1) + ";"), std::string::npos) << msg;
    EXPECT_NEAR(refused["refused_at_s"].get<double>(), fits["before_rotation_s"].get<double>(), 1e-12) << v;
  }
}

// The tricubic filter's wider halo (4 voxels, not 3) on a PE whose memory
// holds the trilinear frame exactly: refused in one line naming the filter
// and the halo. box64 on 4096 PEs: 4^3 blocks, (4 + 8)^3 = 1728 one-byte
// voxels against (4 + 6)^3 = 1000, so the tricubic frame needs 728 bytes more.
TEST(SimdMemory, TricubicHaloThatDoesNotFitIsRefused) {
  const json tri = render_box(test::source_path("platforms/mp2-4096.xml"), "0");
  const json cub = render_box(test::source_path("platforms/mp2-4096.xml"), "0", "tricubic");
  ASSERT_FALSE(tri.contains("error") || cub.contains("error")) << tri.dump() << cub.dump();
  EXPECT_EQ(cub["used"].get<uint64_t>() - tri["used"].get<uint64_t>(), 728u);
  const std::string small = mp2_with_memory(tri["used"].get<uint64_t>());
  EXPECT_FALSE(render_box(small, "0").contains("error"));
  const json refused = render_box(small, "0", "tricubic");
  ASSERT_TRUE(refused.contains("error")) << refused.dump();
  const std::string msg = refused["error"].get<std::string>();
  EXPECT_EQ(msg.rfind("variant 0 (tricubic filter, halo 4) needs " + cub["used"].dump() + " bytes", 0), 0u) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

// Property: the static balancing on the machine is the plan of the node
// counts: the same rounds, nodes moved and transfers, and the counts after.
TEST(SimdBalancing, StaticBalancingCarriesOutThePlan) {
  const json out = render_box(test::source_path("platforms/mp2-4096.xml"), "3");
  ASSERT_FALSE(out.contains("error")) << out.dump();
  std::vector<uint32_t> counts = out["nodes_per_pe"]["before_balancing"].get<std::vector<uint32_t>>();
  const StaticPlan plan = plan_static_balance(counts, 4); // the scene's default slack
  uint64_t moved = 0;
  for (const NodeMove& mv : plan.moves) {
    counts[mv.from] -= mv.count;
    counts[mv.to] += mv.count;
    moved += mv.count;
  }
  EXPECT_EQ(out["load_balancing"]["iterations"].get<uint64_t>(), plan.iterations);
  EXPECT_EQ(out["load_balancing"]["transfers"].get<uint64_t>(), plan.moves.size());
  EXPECT_EQ(out["load_balancing"]["nodes_moved"].get<uint64_t>(), moved);
  EXPECT_EQ(out["nodes_per_pe"]["after_balancing"].get<std::vector<uint32_t>>(), counts);
}

// Property: the pure torus of balance_plan.hpp is the machine's X-net.
TEST(SimdBalancing, TorusNeighbourIsTheXnet) {
  const Topology t{4, 8, 2, 2};
  for (uint32_t p = 0; p < t.pe_count(); ++p)
    for (int d = 0; d < x_net_dirs; ++d)
      EXPECT_EQ(torus_neighbour(PeGrid{t.rows, t.cols}, p, d), t.neighbour(p, all_dirs[static_cast<size_t>(d)]))
          << p << " " << d;
}

// Static balancing by predicted cost (--balance-by work): the same nodes,
// placed by the cycles the rotation is predicted to charge for them; the
// image stays (balancing moves work, not samples: tolerance 0), the report
// says which criterion ran, and nodes move.
TEST(SimdBalancing, ByPredictedCostKeepsTheImage) {
  const json r = json::parse(test::run_isolated([] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    json out = json::array();
    for (bool by_work : {false, true}) {
      RenderRequest req;
      req.scene.volume_source = "brain64";
      req.scene.threshold = 97;
      req.scene.view_deg = {30, 20, 0};
      req.variant = "5";
      req.compare_with_raycaster = false;
      req.mimd.balance_by_work = by_work;
      const RenderOutcome o = render(sim, req);
      std::vector<float> c;
      for (uint32_t y = 0; y < o.image.height(); ++y)
        for (uint32_t x = 0; x < o.image.width(); ++x)
          c.push_back(o.image.c(x, y));
      out.push_back({{"c", c}, {"lb", o.report["load_balancing"]}, {"max", o.report["nodes"]["max_per_pe"]}});
    }
    return out.dump();
  }));
  EXPECT_EQ(r[0]["c"], r[1]["c"]);
  EXPECT_EQ(r[0]["lb"]["balance_by"], "nodes");
  EXPECT_EQ(r[1]["lb"]["balance_by"], "work");
  EXPECT_GT(r[1]["lb"]["nodes_moved"].get<uint64_t>(), 0u);
  EXPECT_NE(r[0]["lb"]["nodes_moved"], r[1]["lb"]["nodes_moved"]);
}

// [render] static_balancing = "passes" against the paper's serial
// transfers, on several volumes and machine sizes: the same nodes, the
// same largest count after balancing (the cap ceil(total / PEs), which
// neither goes below nor stops above; exact: they are counts), no PE above
// it, the same image (balancing moves work, not samples: tolerance 0), its
// transfers in router passes (each a plural send: at least one, at most
// the transfers) and timed as set-up the same way (load_balancing.time_s
// is time_s.load_balancing); on 16384 PEs in less simulated time than
// one transfer at a time.
TEST(SimdBalancing, PassesReachThePapersBalancedLoad) {
  struct Case {
    const char* platform;
    const char* volume;
    double threshold;
  };
  for (const Case& c : {Case{"platforms/mp2-4096.xml", "box64", 0}, Case{"platforms/mp2-4096.xml", "brain64", 97},
                        Case{"platforms/mp1-1024.xml", "brain64", 97}, Case{"platforms/mp2-16384.xml", "box128", 0}}) {
    const json r = json::parse(test::run_isolated([&] {
      Simulation sim(test::source_path(c.platform));
      json out = json::array();
      for (const char* how : {"serial", "passes"}) {
        RenderRequest req;
        req.scene.volume_source = c.volume;
        req.scene.threshold = c.threshold;
        req.scene.view_deg = {30, 20, 0};
        set_setting(req.scene.render, "static_balancing", how);
        req.variant = "5";
        req.compare_with_raycaster = false;
        const RenderOutcome o = render(sim, req);
        out.push_back({{"digest", o.report["image"]["float_digest"]},
                       {"lb", o.report["load_balancing"]},
                       {"setup_s", o.report["time_s"]["load_balancing"]},
                       {"nodes", o.report["nodes"]["total"]},
                       {"after", o.report["nodes_per_pe"]["after_balancing"]}});
      }
      return out.dump();
    }));
    const std::string where = std::string(c.volume) + " on " + c.platform;
    const json &serial = r[0], &passes = r[1];
    EXPECT_EQ(serial["digest"], passes["digest"]) << where;
    ASSERT_EQ(serial["nodes"], passes["nodes"]) << where;
    const auto a = serial["after"].get<std::vector<uint32_t>>(), b = passes["after"].get<std::vector<uint32_t>>();
    const uint64_t total = serial["nodes"].get<uint64_t>();
    const auto cap = static_cast<uint32_t>((total + b.size() - 1) / b.size());
    EXPECT_EQ(*std::max_element(a.begin(), a.end()), *std::max_element(b.begin(), b.end())) << where;
    EXPECT_EQ(*std::max_element(b.begin(), b.end()), cap) << where;
    EXPECT_FALSE(serial["lb"].contains("passes")) << where; // the default report as it was
    const uint64_t transfers = passes["lb"]["transfers"].get<uint64_t>();
    ASSERT_GT(transfers, 0u) << where;
    EXPECT_GE(passes["lb"]["passes"].get<uint64_t>(), 1u) << where;
    EXPECT_LE(passes["lb"]["passes"].get<uint64_t>(), transfers) << where;
    EXPECT_EQ(passes["lb"]["iterations"].get<uint64_t>(), 1u) << where;
    EXPECT_EQ(passes["lb"]["time_s"], passes["setup_s"]) << where;
    EXPECT_GT(passes["setup_s"].get<double>(), 0.0) << where;
    if (std::string(c.platform).find("16384") != std::string::npos) {
      EXPECT_LT(passes["setup_s"].get<double>(), serial["setup_s"].get<double>()) << where;
    }
  }
}

// A sub-volume longer in z than the halo'd x-y face (32x32x160 on 4096
// PEs: blocks of 2x2x10, halo 2): the y phase of the halo exchange sends
// the largest slab (6 x 10 x 2 voxels), not the z phase (6 x 6 x 2). The
// records buffer once took its size from the z phase and overran here
// (caught on a 256^3 frame on 16K PEs). The image must match the ray
// caster to compositing's rounding (1e-5) and not be blank.
TEST(SimdHalo, SlabsOfEveryShapeFitTheRecordsBuffer) {
  const std::string dir = test::temp_dir("halo-shape");
  std::string raw(32 * 32 * 160, '\0');
  for (size_t z = 20; z < 140; ++z)
    for (size_t y = 8; y < 24; ++y)
      for (size_t x = 8; x < 24; ++x)
        raw[(z * 32 + y) * 32 + x] = char(200);
  test::write_text(dir + "/tall.raw", raw);
  const json r = json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    RenderRequest req;
    req.scene.volume_source = dir + "/tall.raw";
    req.scene.raw = RawFormat{{32, 32, 160}, "uint8"};
    req.scene.view_deg = {30, 20, 0};
    const RenderOutcome o = render(sim, req);
    double sum = 0;
    for (uint32_t y = 0; y < o.image.height(); ++y)
      for (uint32_t x = 0; x < o.image.width(); ++x)
        sum += o.image.c(x, y);
    return json{{"sub", o.report["layout"]["sub_volume"]}, {"halo", o.report["layout"]["halo"]},
                {"max_abs", o.report["image"]["max_abs_diff_float_vs_reference"]}, {"sum", sum}}
        .dump();
  }));
  EXPECT_EQ(r["sub"], json::parse("[2, 2, 10]"));
  EXPECT_EQ(r["halo"], 2);
  EXPECT_LE(r["max_abs"].get<double>(), 1e-5);
  EXPECT_GT(r["sum"].get<double>(), 1.0);
}

// The PEs' blocks share one store of the padded volume (core/sampling.hpp,
// PeBlocks), yet the halo exchange still carries the data: a halo record
// changed in transit reaches its destination PE and, as the later phases
// carry the x halo on, the PEs that receive it from there, and no other.
// Voxel q, a corner of the sender's own block, lies in 8 windows with
// halo 2: the 4 PEs in the destination's column of blocks (x) hold the
// changed value, the 4 in the sender's the volume's. Every other voxel of
// every window is the classified volume's (0 beyond it), compared exactly.
namespace {

// The transit check below on classified volume `c`: what each window
// holds where the changed record went, and every other voxel compared.
json halo_with_a_record_changed(const Classified& c) {
  return json::parse(test::run_isolated([&] {
    Simulation sim(test::source_path("platforms/mp2-4096.xml"));
    const Layout L = make_layout(sim.machine().topology(), c.dims);
    uint32_t src = 0, dst = 0;
    bool done = false;
    sim.machine().set_transit_hook([&](const TransitEvent& e, std::span<std::byte> rec) {
      const auto b = L.block_of_pe(e.src_pe);
      bool interior = true; // a block away from the volume's faces
      for (int i = 0; i < 3; ++i)
        interior = interior && b[i] > 0 && b[i] + 1 < L.blocks[i];
      if (done || e.label != "halo_x+" || !interior)
        return;
      const float bad = 7.0f;
      std::memcpy(rec.data(), &bad, sizeof bad); // the message's first record's opacity
      src = e.src_pe;
      dst = e.dst_pe;
      done = true;
    });
    json j;
    sim.run([&](Machine& m) {
      PeBlocks blk = exchange_halo(m, L, c, 2);
      const auto q = halo_send_box(blk[src], L, 0, +1).lo; // the changed record's voxel
      const float want_q = c.opacity[linear_index(c.dims, uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2]))];
      uint64_t wrong = 0, checked = 0, changed_in_dst_column = 0, volume_in_src_column = 0;
      for (uint32_t p = 0; p < blk.size(); ++p) {
        const LocalBlock& b = blk[p];
        if (b.contains(q[0], q[1], q[2])) {
          const float a = b.at(q[0], q[1], q[2]).a;
          changed_in_dst_column += a == 7.0f && L.block_of_pe(p)[0] == L.block_of_pe(dst)[0];
          volume_in_src_column += a == want_q && L.block_of_pe(p)[0] == L.block_of_pe(src)[0];
        }
        for (int64_t z = b.origin[2] - b.h; z < b.origin[2] - b.h + b.ext[2]; ++z)
          for (int64_t y = b.origin[1] - b.h; y < b.origin[1] - b.h + b.ext[1]; ++y)
            for (int64_t x = b.origin[0] - b.h; x < b.origin[0] - b.h + b.ext[0]; ++x) {
              if (x == q[0] && y == q[1] && z == q[2])
                continue;
              const bool in = in_volume(c.dims, {x, y, z});
              const uint64_t gi = in ? linear_index(c.dims, uint32_t(x), uint32_t(y), uint32_t(z)) : 0;
              const Voxel2 want = in ? Voxel2{c.opacity[gi], c.intensity[gi]} : Voxel2{0, 0};
              const Voxel2 got = b.at(x, y, z);
              wrong += std::memcmp(&got, &want, sizeof got) != 0;
              ++checked;
            }
      }
      j = {{"changed_in_dst_column", changed_in_dst_column}, {"volume_in_src_column", volume_in_src_column},
           {"wrong", wrong}, {"checked", checked}, {"coded", blk.coded()}};
    });
    j["done"] = done;
    return j.dump();
  }));
}

void expect_only_the_sent_to_pes_changed(const json& r) {
  ASSERT_TRUE(r["done"].get<bool>()) << "no halo_x+ message from an interior block";
  EXPECT_EQ(r["changed_in_dst_column"].get<uint64_t>(), 4u);
  EXPECT_EQ(r["volume_in_src_column"].get<uint64_t>(), 4u);
  EXPECT_EQ(r["wrong"].get<uint64_t>(), 0u);
  EXPECT_GT(r["checked"].get<uint64_t>(), uint64_t{4096} * 8 * 8 * 8 - 10); // 4^3 blocks, halo 2, q left out
}

} // namespace

TEST(SimdHalo, ARecordChangedInTransitReachesOnlyThePesItIsSentTo) {
  Classified c;
  c.dims = {64, 64, 64};
  c.opacity.resize(64 * 64 * 64);
  c.intensity.resize(c.opacity.size());
  for (size_t i = 0; i < c.opacity.size(); ++i) { // every voxel different
    c.opacity[i] = float(i % 1000) / 1000.0f;
    c.intensity[i] = float(i) / float(c.opacity.size());
  }
  const json r = halo_with_a_record_changed(c);
  EXPECT_FALSE(r["coded"].get<bool>());
  expect_only_the_sent_to_pes_changed(r);
}

// The same with the blocks' store of codes (an unshaded volume of byte
// values whose value 0 classifies to (0, 0)): the record changed in
// transit (a pair no code stands for) reaches the same PEs, and every
// other voxel of every window reads the classified floats bit for bit.
TEST(SimdHalo, ACodedStoreReadsTheClassifiedPairsAndTakesAChangedRecord) {
  Volume v;
  v.dims = {64, 64, 64};
  v.v.resize(v.size());
  for (size_t i = 0; i < v.v.size(); ++i)
    v.v[i] = float((i * 7) % 251); // neighbours differ
  // Value 0 classifies to (0, 0), and (a store of the codes XOR 10) only 10 does.
  for (const double at_zero : {0.0, 0.25}) {
    const TransferFunction opacity{{{0, at_zero}, {10, 0}, {250, 0.9}}},
        intensity{{{0, at_zero}, {10, 0}, {100, 1}, {250, 0.3}}};
    const Classified c = classify(v, opacity, intensity, std::nullopt);
    ASSERT_TRUE(c.coded());
    EXPECT_EQ(c.code_of_zero(), at_zero == 0 ? 0 : 10);
    const json r = halo_with_a_record_changed(c);
    EXPECT_TRUE(r["coded"].get<bool>()) << at_zero;
    expect_only_the_sent_to_pes_changed(r);
  }
}

// Without a code for (0, 0) (what the padding must read) the blocks keep
// the pairs: a transfer function whose opacity is never 0.
TEST(SimdHalo, NoCodeForZeroKeepsThePairs) {
  Volume v;
  v.dims = {64, 64, 64};
  v.v.assign(v.size(), 3.0f);
  const Classified c = classify(v, TransferFunction{{{0, 0.5}}}, TransferFunction{{{0, 1}}}, std::nullopt);
  ASSERT_TRUE(c.coded());
  const Layout L = make_layout(PeGrid{64, 64}, c.dims);
  EXPECT_FALSE(PeBlocks(L, c, 2).coded());
}
