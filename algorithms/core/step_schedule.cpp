#include "step_schedule.hpp"

#include "zeroed_buffer.hpp"

#include <algorithm>
#include <bit>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <system_error>
#include <thread>

namespace pwsim {

namespace {

// The multigraph's parallel edges as one: bundle b joins left vertex u
// (first[u] <= b < first[u + 1]) to right vertex sink[b] by count[b]
// edges. A left vertex's bundles are in increasing order of their sinks.
struct Bundles {
  std::vector<uint32_t> first, sink, count;
};

// A part of the bundles' edges: a regular subgraph, as the bundles it has
// edges of (increasing indices, so left-major) and how many of each. Its
// memory is not cleared when it is made, and is kept for other parts
// (Splitter::spare_): a split writes its halves before it reads them.
struct Share {
  uint32_t bundle, count;
};
struct Part {
  std::unique_ptr<Share[]> share;
  size_t size = 0, room = 0;
  std::span<const Share> shares() const { return {share.get(), size}; }
};

// Left vertex u's bundles from its `degree` sinks `row`: its runs of one
// sink (a block's neighbouring voxels mostly go to one PE), sorted by sink
// and merged.
void bundle_row(std::span<const uint32_t> row, std::vector<std::pair<uint32_t, uint32_t>>& runs,
                std::vector<uint32_t>& sink, std::vector<uint32_t>& count) {
  runs.clear();
  for (size_t j = 0; j < row.size();) {
    size_t k = j + 1;
    while (k < row.size() && row[k] == row[j])
      ++k;
    runs.push_back({row[j], static_cast<uint32_t>(k - j)});
    j = k;
  }
  std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t i = 0; i < runs.size();) {
    uint32_t m = 0;
    size_t k = i;
    for (; k < runs.size() && runs[k].first == runs[i].first; ++k)
      m += runs[k].second;
    sink.push_back(runs[i].first);
    count.push_back(m);
    i = k;
  }
}

// The bundles of the left-major `sinks` (`degree` a left vertex), made in
// parts a team may share and joined in the parts' order.
Bundles make_bundles(uint32_t left, uint32_t degree, const std::vector<uint32_t>& sinks, HostTeam* team) {
  struct Made {
    std::vector<uint32_t> per_left, sink, count;
  };
  std::mutex mutex;
  std::map<size_t, Made> parts; // by their first left vertex
  for_parts(team, left, std::max<size_t>(1, kHostPartLeast / degree), [&](size_t lo, size_t hi) {
    Made m;
    std::vector<std::pair<uint32_t, uint32_t>> runs;
    for (size_t u = lo; u < hi; ++u) {
      const size_t before = m.sink.size();
      bundle_row({sinks.data() + u * degree, degree}, runs, m.sink, m.count);
      m.per_left.push_back(static_cast<uint32_t>(m.sink.size() - before));
    }
    const std::lock_guard lock(mutex);
    parts.emplace(lo, std::move(m));
  });
  Bundles g;
  g.first.reserve(size_t{left} + 1);
  g.first.push_back(0);
  for (auto& [lo, m] : parts) {
    for (uint32_t k : m.per_left)
      g.first.push_back(g.first.back() + k);
    g.sink.insert(g.sink.end(), m.sink.begin(), m.sink.end());
    g.count.insert(g.count.end(), m.count.begin(), m.count.end());
    std::vector<uint32_t>().swap(m.sink);
    std::vector<uint32_t>().swap(m.count);
  }
  return g;
}

// The recursive split of regular parts into halves, down to matchings.
// A part of degree d (even) splits so: each bundle gives half its edges
// to each half; the bundles with an odd count leave one edge each, and
// these odd edges (every vertex has an even number of them) are oriented
// along closed cycles, each edge taken from its left end to its right one
// going to the first half, the others to the second. The cycles come from
// a pairing of each vertex's odd edges: a left vertex's in the order of
// their sinks, a right vertex's in the order of their left ends, the first
// with the second, the third with the fourth and so on. A cycle that comes
// into a vertex by one edge of a pair leaves by the other, so each vertex
// is left as often as it is entered and each half is d/2-regular. Cycles
// start at the lowest-placed odd edge (left-major) not yet on one, that
// edge going left to right. A matching (degree 1) of colour c is written
// as its bundles, one a left vertex, at matchings[c * left, (c + 1) * left).
//
// The odd edges' lists: an edge's entry in the left list holds its place
// in the right list (its top bits marking it taken and which half it went
// to), its entry in the right list its place in the left list. Each
// vertex's entries start at an even place (every vertex has an even number
// of them), so an entry's pair is its neighbour: place ^ 1. A cycle's step
// reads one entry of each list and marks one.
//
// The two halves of a split are independent, so with a team the first of
// a large split is offered there, to be split by a splitter of its own,
// while this one splits the second; each part's split is the same whoever
// makes it.
class Splitter {
public:
  // With a team, halves of at least `offer_least` shares are offered
  // there; smaller ones are split here, with this splitter's lists and
  // spare parts (a splitter of their own would make its memory afresh).
  Splitter(const Bundles& g, uint32_t left, uint32_t right, uint32_t* matchings, std::stop_token stop, HostTeam* team,
           size_t offer_least)
      : g_(g), left_(left), right_(right), matchings_(matchings), stop_(std::move(stop)), team_(team),
        offer_least_(offer_least) {}

  // Colours `p` (`d`-regular) with colours [base, base + d).
  void colour(Part p, uint32_t d, uint32_t base) {
    if (stop_.stop_requested())
      throw Stopped();
    if (d == 1) {
      if (p.size != left_)
        throw std::logic_error("Splitter: a matching without one edge a left vertex");
      uint32_t* row = matchings_ + size_t{base} * left_;
      for (size_t i = 0; i < p.size; ++i)
        row[i] = p.share[i].bundle;
      spare_.push_back(std::move(p));
      return;
    }
    if (d == 2) { // the two matchings at once, without halves
      orient(p);
      last_split(p, matchings_ + size_t{base} * left_);
      spare_.push_back(std::move(p));
      return;
    }
    Part first = room_for(p.size), second = room_for(p.size);
    orient(p);
    halves(p, first, second);
    spare_.push_back(std::move(p)); // for the halves' halves
    const uint32_t h = d / 2;
    if (!team_ || first.size < offer_least_) {
      colour(std::move(first), h, base);
      colour(std::move(second), h, base + h); // one after the other on one thread
      return;
    }
    HostTeam::Task half;
    half.run = [this, &first, h, base] {
      Splitter(g_, left_, right_, matchings_, stop_, team_, offer_least_).colour(std::move(first), h, base);
    };
    team_->offer(half);
    try {
      colour(std::move(second), h, base + h);
    } catch (...) {
      team_->withdraw(half);
      throw;
    }
    team_->finish(half); // rethrows the half's (out of memory, Stopped): the caller's, as on one thread
  }

private:
  static constexpr uint32_t kTaken = 0x80000000u, kFirst = 0x40000000u, kPlace = ~(kTaken | kFirst);

  // A part with room for `n` shares: a spare one if one has the room.
  Part room_for(size_t n) {
    for (size_t i = spare_.size(); i-- > 0;)
      if (spare_[i].room >= n) {
        Part p = std::move(spare_[i]);
        spare_.erase(spare_.begin() + static_cast<std::ptrdiff_t>(i));
        p.size = 0;
        return p;
      }
    Part p;
    p.share.reset(new Share[n]);
    p.room = n;
    return p;
  }

  // The odd edges' lists and the cycles: lefts_[k], the part's k-th odd
  // bundle's edge, marked kFirst when it goes to the first half.
  void orient(const Part& p) {
    // The odd edges, left-major, each holding its right end until the
    // right list is made, and how many each right vertex has.
    lefts_.clear();
    at_right_.assign(size_t{right_} + 1, 0);
    for (const Share& s : p.shares()) {
      if (!(s.count & 1))
        continue;
      const uint32_t r = g_.sink[s.bundle];
      lefts_.push_back(r);
      ++at_right_[r + 1];
    }
    for (uint32_t r = 0, at = 0; r < right_; ++r) { // each right vertex's first place
      const uint32_t n = at_right_[r + 1];
      at_right_[r] = at;
      at += n;
    }
    const auto odd = static_cast<uint32_t>(lefts_.size());
    rights_.resize(odd);
    for (uint32_t k = 0; k < odd; ++k) { // in the order of their left ends
      const uint32_t q = at_right_[lefts_[k]]++;
      rights_[q] = k;
      lefts_[k] = q;
    }
    // The cycles.
    for (uint32_t start = 0; start < odd; ++start) {
      if (lefts_[start] & kTaken)
        continue;
      uint32_t k = start;
      do {
        const uint32_t q = lefts_[k];
        lefts_[k] = q | kTaken | kFirst;        // left to right
        const uint32_t back = rights_[q ^ 1];   // right to left: q's pair at its right end
        __builtin_prefetch(&rights_[(lefts_[back ^ 1] & kPlace) ^ 1]); // the next step's
        lefts_[back] |= kTaken;
        k = back ^ 1;                           // back's pair at its left end
      } while (k != start);
    }
  }

  // The halves of `p`, oriented.
  void halves(const Part& p, Part& first, Part& second) const {
    Share *f = first.share.get(), *t = second.share.get();
    uint32_t k = 0;
    for (const Share& s : p.shares()) {
      uint32_t a = s.count >> 1, c = a;
      if (s.count & 1)
        ((lefts_[k++] & kFirst) ? a : c) += 1;
      *f = {s.bundle, a};
      f += a != 0;
      *t = {s.bundle, c};
      t += c != 0;
    }
    first.size = static_cast<size_t>(f - first.share.get());
    second.size = static_cast<size_t>(t - second.share.get());
  }

  // The two matchings of `p` (2-regular, oriented) as rows of the
  // matchings: a bundle of two edges is in both, one of one edge in its
  // half's.
  void last_split(const Part& p, uint32_t* rows) const {
    uint32_t u = 0, k = 0;
    for (const Share& s : p.shares()) {
      while (g_.first[u + 1] <= s.bundle)
        ++u;
      if (s.count == 2) {
        rows[u] = rows[left_ + u] = s.bundle;
      } else {
        rows[(lefts_[k++] & kFirst) ? u : left_ + u] = s.bundle;
      }
    }
  }

  const Bundles& g_;
  uint32_t left_, right_;
  uint32_t* matchings_;
  std::stop_token stop_;
  HostTeam* team_;
  size_t offer_least_;
  // A split's lists, kept for the next (smaller) split.
  std::vector<uint32_t> lefts_, rights_, at_right_;
  std::vector<Part> spare_; // parts done with, their memory for others
};

// Every left vertex has `degree` edges (by the sinks' count), every right
// one as many, and the degree is a power of two.
bool is_regular_bipartite(uint32_t left, uint32_t right, const std::vector<uint32_t>& sinks, uint32_t degree) {
  if (degree == 0 || !std::has_single_bit(degree) || sinks.size() != uint64_t{left} * degree ||
      sinks.size() > (size_t{1} << 30)) // a place in the odd edges' lists has 30 bits
    return false;
  std::vector<uint32_t> dr(right, 0);
  for (uint32_t r : sinks) {
    if (r >= right)
      return false;
    ++dr[r];
  }
  for (uint32_t d : dr)
    if (d != degree)
      return false;
  return true;
}

// The colours of the edges from the matchings: a bundle's edges (in the
// order of their places) take its colours in increasing order. Written
// over `sinks`, left vertex by left vertex, in runs of left vertices whose
// rows of the matchings are read together.
void colours_of_edges(uint32_t left, uint32_t degree, const Bundles& g, const uint32_t* matchings,
                      std::vector<uint32_t>& sinks, HostTeam* team) {
  constexpr uint32_t kRun = 64;
  for_parts(team, left, std::max<size_t>(kRun, kHostPartLeast / degree), [&](size_t lo, size_t hi) {
    std::vector<uint32_t> places(size_t{kRun} * degree), next;
    for (size_t u0 = lo; u0 < hi; u0 += kRun) {
      const size_t u1 = std::min<size_t>(hi, u0 + kRun);
      const uint32_t b0 = g.first[u0];
      next.assign(g.first[u1] - b0, 0);
      // Each bundle's places, in order: places[(u - u0) * degree + next[b]...].
      for (size_t u = u0; u < u1; ++u) {
        uint32_t at = 0;
        for (uint32_t b = g.first[u]; b < g.first[u + 1]; ++b) {
          next[b - b0] = at;
          at += g.count[b];
        }
        const uint32_t* sink = g.sink.data() + g.first[u];
        const auto n_b = g.first[u + 1] - g.first[u];
        uint32_t* row = sinks.data() + u * degree;
        uint32_t* out = places.data() + (u - u0) * degree;
        uint32_t b = 0;
        for (uint32_t j = 0; j < degree; ++j) {
          if (sink[b] != row[j])
            b = static_cast<uint32_t>(std::lower_bound(sink, sink + n_b, row[j]) - sink);
          out[next[g.first[u] - b0 + b]++] = j;
        }
        for (uint32_t k = g.first[u]; k < g.first[u + 1]; ++k)
          next[k - b0] -= g.count[k]; // back to the bundle's first place
      }
      for (uint32_t c = 0; c < degree; ++c) {
        const uint32_t* m = matchings + size_t{c} * left;
        for (size_t u = u0; u < u1; ++u) {
          if (m[u] < g.first[u] || m[u] >= g.first[u + 1])
            throw std::logic_error("edge colouring: a matching without an edge at a left vertex");
          sinks[u * degree + places[(u - u0) * degree + next[m[u] - b0]++]] = c;
        }
      }
    }
  });
}

} // namespace

std::vector<uint32_t> edge_colour_regular_bipartite(uint32_t left, uint32_t right, std::vector<uint32_t> sinks,
                                                    uint32_t degree, unsigned threads, std::stop_token stop,
                                                    HostTeam* team) {
  if (!is_regular_bipartite(left, right, sinks, degree))
    return {};
  // threads - 1 helpers of its own, on the caller's team or on one made
  // here; they leave when this colouring is over.
  HostTeam own;
  if (!team && threads > 1)
    team = &own;
  bool over = false;
  std::vector<std::jthread> helpers;
  struct Ending { // first out of scope, however it is left: the helpers leave, then are joined
    HostTeam* team;
    bool& over;
    ~Ending() {
      if (team)
        team->end(over);
    }
  } ending{team, over};
  for (unsigned t = 1; t < threads; ++t) {
    try {
      helpers.emplace_back([team, &over] { team->help(&over); });
    } catch (const std::system_error&) {
      break; // no thread to be had: fewer help
    }
  }
  const Bundles g = make_bundles(left, degree, sinks, team);
  Part whole;
  whole.share.reset(new Share[g.sink.size()]);
  whole.size = whole.room = g.sink.size();
  for (uint32_t b = 0; b < whole.size; ++b)
    whole.share[b] = {b, g.count[b]};
  // Every matching's row is written by a split, an unwritten one found
  // by colours_of_edges.
  UnfilledArray<uint32_t> matchings(sinks.size());
  for_parts(team, matchings.size(), kHostPartLeast,
            [&](size_t lo, size_t hi) { std::fill(matchings.data() + lo, matchings.data() + hi, UINT32_MAX); });
  // Halves are offered down to a 32nd of the bundles (five levels at
  // least), enough for a few threads to share.
  const size_t offer_least = std::max<size_t>(1, whole.size / 32);
  Splitter(g, left, right, matchings.data(), std::move(stop), team, offer_least)
      .colour(std::move(whole), degree, 0);
  colours_of_edges(left, degree, g, matchings.data(), sinks, team);
  return sinks;
}

} // namespace pwsim
