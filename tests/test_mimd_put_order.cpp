// The MIMD frame's puts, PE by PE, pinned: each PE's sequence of messages
// (destination, label, bytes on the wire, in the order it puts them) on
// t3d-16, box64, with the reference fidelity, as a 64-bit FNV-1a digest
// and a count. The host-side structures behind the sends (a PE's outbox of
// the destinations it reaches, flushed in destination order; static
// balancing's all-gather with its loads kept once for the frame; the halo
// messages read from one store of the volume) must not change what any PE
// sends or in what order: the pins are those of the program that kept a
// buffer for every destination PE and a copy of every load on every PE.
// A frame whose messages change on purpose (a new cost, another flush
// rule) changes its pin here: rerun and read the failure's numbers.
#include <algorithm>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness.hpp"
#include "render.hpp"
#include "simulation.hpp"
#include "timeline.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

struct Puts {
  uint64_t count = 0, digest = 0;
};

// The frame's timeline (every PE traced): each put's source, destination,
// label and bytes, grouped by source in put order, digested.
Puts puts_of(const std::string& variant) {
  const json out = json::parse(test::run_isolated([&] {
    SimulationOptions so;
    so.mimd_fidelity = Fidelity::reference;
    Simulation sim(test::source_path("platforms/t3d-16.xml"), so);
    Timeline tl(16, TimelineOptions{});
    RenderRequest req;
    req.scene.volume_source = "box64";
    req.scene.view_deg = {30, 20, 0};
    req.variant = variant;
    req.compare_with_raycaster = false;
    req.timeline = &tl;
    render(sim, req);
    std::ostringstream os;
    tl.write(os);
    return os.str();
  }));
  // A put is a flow: its start ("s") on the sender's track, its end ("f",
  // with the bytes) on the receiver's, the same id; ids follow put order.
  std::map<uint64_t, json> starts, ends;
  for (const json& e : out.at("traceEvents"))
    if (e.value("cat", "") == "message")
      (e.at("ph") == "s" ? starts : ends)[e.at("id").get<uint64_t>()] = e;
  std::vector<std::pair<uint32_t, std::string>> text;
  for (const auto& [id, s] : starts) {
    const json& f = ends.at(id);
    text.emplace_back(s.at("tid").get<uint32_t>(), std::to_string(s.at("tid").get<uint32_t>()) + ">" +
                                                      std::to_string(f.at("tid").get<uint32_t>()) + " " +
                                                      s.at("name").get<std::string>() + " " +
                                                      std::to_string(f.at("args").at("bytes").get<uint64_t>()) + ";");
  }
  // Each PE's own order only: how the PEs' puts interleave is the network's.
  std::stable_sort(text.begin(), text.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  Puts p;
  p.count = text.size();
  p.digest = 0xcbf29ce484222325ull;
  for (const auto& [src, t] : text)
    for (const unsigned char c : t)
      p.digest = (p.digest ^ c) * 0x100000001b3ull;
  return p;
}

void expect_pinned(const std::string& variant, uint64_t count, uint64_t digest) {
  const Puts p = puts_of(variant);
  EXPECT_EQ(p.count, count) << "variant " << variant;
  EXPECT_EQ(p.digest, digest) << "variant " << variant << ": digest 0x" << std::hex << p.digest;
}

} // namespace

// Variant 0: every voxel's sample, buffered per destination (flush_records).
TEST(MimdPutOrder, Variant0) { expect_pinned("0", 1166, 0xe7171da6b8b1873full); }

// Variant 5: the halo, the all-gather of the loads, the static moves, the samples.
TEST(MimdPutOrder, Variant5) { expect_pinned("5", 264, 0x3ff249746a06b864ull); }

// Work stealing: the samples of stolen items join the thief's buffers.
TEST(MimdPutOrder, Dynamic) { expect_pinned("dynamic", 208, 0x874fa0ea4e870a85ull); }

// Pre-compositing: one message of segments per destination, in destination order.
TEST(MimdPutOrder, Precomposite) { expect_pinned("precomposite", 150, 0x6a23eb1834b0573eull); }
