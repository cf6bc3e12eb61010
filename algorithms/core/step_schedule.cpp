#include "step_schedule.hpp"

#include "zeroed_buffer.hpp"

#include <algorithm>
#include <bit>
#include <exception>
#include <span>
#include <system_error>
#include <thread>

namespace pwsim {

namespace {

// One edge of the multigraph being split: its right end (offset by
// `left`, so both ends index one vertex array) and its index in the
// caller's list. Its left end is implied by the index: the caller lists
// each left vertex's edges together, `degree` of them (id >> shift).
struct WalkEdge {
  uint32_t hi, id;
};

// An edge as seen from its left end: the edge's index in the caller's
// list and where the same edge sits in its right end's list (its twin),
// with the top bit set once a walk has taken the edge. The right end is
// the right vertex whose list holds the twin (twin / d). A right end's
// list holds the twins alone (where the edge sits in its left end's list,
// the top bit the same mark): the edge's index is read there. A walk
// reads only its current vertex's list and marks the twin in the list it
// goes to next.
struct HalfEdge {
  uint32_t id, twin;
};
constexpr uint32_t kTaken = 0x80000000u;

// A splitter's half-edge lists: every left vertex's (ids and twins) and
// every right vertex's (twins).
struct EdgeLists {
  std::span<HalfEdge> left;
  std::span<uint32_t> right;
};

// How a split reads and writes its left vertices' lists. Paired: ids and
// twins (HalfEdge). Twins alone: the first split's, whose edges are in the
// order of their ids (each left vertex's together), so an edge's place in
// its left end's list is its id: half the lists' bytes.
struct PairedLeft {
  HalfEdge* l;
  uint32_t id(uint32_t a) const { return l[a].id; }
  uint32_t& twin(uint32_t a) const { return l[a].twin; }
  void set(uint32_t a, uint32_t id, uint32_t twin) const { l[a] = {id, twin}; }
};
struct TwinLeft {
  uint32_t* l;
  uint32_t id(uint32_t a) const { return a; }
  uint32_t& twin(uint32_t a) const { return l[a]; }
  void set(uint32_t a, uint32_t id, uint32_t twin) const {
    if (id != a)
      throw std::logic_error("EulerSplitter: a twins-only list of edges not in the order of their ids");
    l[a] = twin;
  }
};

// The Euler-split recursion over one array of edges, split in place: a
// range's first half becomes the edges of one colour class, its second half
// the other's, each in the order the walks took them. The walks read only
// the half-edge lists, so they write the halves straight over the range.
// Every colour class is a perfect matching of the left vertices, so at the
// end colour c's edges are es[c * left, (c + 1) * left): the array is the
// colouring, and no colour is written per edge while the lists exist.
// Every range is a regular graph on every vertex (the input is, and each
// half of a split), so vertex v's d half-edges sit at [v * d, (v + 1) * d)
// of its side's lists: nothing to count. A splitter's lists are spans of
// vertices x d half-edges, reused by every smaller range it splits.
//
// The two halves of a split are independent graphs (no edge in common), so
// with a team (HostTeam) the first half is offered there, to be
// coloured by a splitter of its own in the other half of the lists, while
// this one colours the second. Every walk is the walk of the one-thread
// recursion, so the colours do not depend on who colours what.
class EulerSplitter {
public:
  // `shift`: log2 of the caller's degree (WalkEdge).
  EulerSplitter(uint32_t left, uint32_t right, EdgeLists lists, int shift, std::stop_token stop, HostTeam* team)
      : left_(left), right_(right), pos_(size_t{left} + right), lists_(lists), shift_(shift),
        stop_(std::move(stop)), team_(team) {}

  // Orders `es` (`degree`-regular on every vertex) by colour: its k-th
  // `degree`-th part is one colour class.
  void colour(std::span<WalkEdge> es, uint32_t degree) {
    if (stop_.stop_requested())
      throw Stopped();
    if (degree == 1)
      return;
    if (degree == 2) {
      colour_cycles(es);
      return;
    }
    split(es, degree);
    const auto first = es.first(es.size() / 2), second = es.subspan(es.size() / 2);
    const uint32_t d = degree / 2;
    if (!team_) {
      colour(first, d);
      colour(second, d);
      return;
    }
    // The first half's lists: the second vertices x d of this splitter's
    // (a split of the other half uses only the first).
    const EdgeLists lists{lists_.left.subspan(size_t{left_} * d, size_t{left_} * d),
                          lists_.right.subspan(size_t{right_} * d, size_t{right_} * d)};
    HostTeam::Task half;
    half.run = [=, this] { EulerSplitter(left_, right_, lists, shift_, stop_, team_).colour(first, d); };
    team_->offer(half);
    try {
      colour(second, d);
    } catch (...) {
      team_->withdraw(half);
      throw;
    }
    team_->finish(half); // rethrows the half's (out of memory, Stopped): the caller's, as on one thread
  }

private:
  // The lists of the d-regular range `es`: vertex v's half-edges in the
  // order of `es`, at v * d of its side's (a right vertex: v - left).
  template <class Left> void make_lists(std::span<const WalkEdge> es, uint32_t d, Left left, std::span<uint32_t> right) {
    for (uint32_t v = 0; v < left_; ++v)
      pos_[v] = v * d;
    for (uint32_t r = 0; r < right_; ++r)
      pos_[left_ + r] = r * d;
    for (const WalkEdge& e : es) {
      const uint32_t a = pos_[e.id >> shift_]++, b = pos_[e.hi]++;
      left.set(a, e.id, b);
      right[b] = a;
    }
  }

  // The last split, of a 2-regular graph (disjoint cycles), and its two
  // colours at once: split's walks, each edge put in the first or the
  // second half by its place in its walk. A walk enters a vertex by one of
  // its two half-edges and leaves by the other (twin ^ 1), the only one
  // not taken, which is the one split's search finds; a walk ends when that
  // half-edge is its start's first. Its start's first half-edge is marked
  // taken here, where split moves its search past it instead. Every cycle
  // has a left vertex, so walks start at left vertices only (the right
  // ones' edges are all taken by then).
  void colour_cycles(std::span<WalkEdge> es) {
    const EdgeLists adj{lists_.left.first(size_t{left_} * 2), lists_.right.first(size_t{right_} * 2)};
    make_lists(es, 2, PairedLeft{adj.left.data()}, adj.right);
    size_t na = 0, nb = es.size() / 2; // as split's
    for (uint32_t v0 = 0; v0 < left_; ++v0) {
      uint32_t p = v0 * 2;
      if (adj.left[p].twin & kTaken)
        continue; // on an earlier walk's cycle
      for (;;) {
        const HalfEdge h = adj.left[p]; // from a left vertex: the first colour
        adj.left[p].twin |= kTaken;
        adj.right[h.twin] |= kTaken;
        es[na++] = {left_ + (h.twin >> 1), h.id};
        const uint32_t q = h.twin ^ 1; // and on from its right end: the second
        if (adj.right[q] & kTaken)
          break;
        const uint32_t a = adj.right[q];
        adj.right[q] |= kTaken;
        adj.left[a].twin |= kTaken;
        es[nb++] = {left_ + (q >> 1), adj.left[a].id};
        p = a ^ 1;
        if (adj.left[p].twin & kTaken)
          break; // back at v0
      }
    }
  }

  // Alternates the edges of closed walks (every degree is even, so a walk
  // returns to where it began) into two halves, each d/2-regular, so each
  // holds half the edges. Walks start at vertex 0, 1, ... in turn (every
  // edge has a left end, so the left vertices are all there are to start
  // from); at a vertex the lowest-placed edge not yet taken is taken. A
  // walk alternates the sides: a step from a left vertex and one from a
  // right vertex.
  void split(std::span<WalkEdge> es, uint32_t d) {
    split_on(es, d, PairedLeft{lists_.left.data()}, lists_.right.first(size_t{right_} * d));
  }

public:
  // split() of the whole multigraph in the caller's order (the first
  // split), on lists of twins alone: `left` and `right` hold left * d and
  // right * d of them.
  void split_first(std::span<WalkEdge> es, uint32_t d, std::span<uint32_t> left, std::span<uint32_t> right) {
    if (stop_.stop_requested())
      throw Stopped();
    split_on(es, d, TwinLeft{left.data()}, right);
  }

private:
  template <class Left> void split_on(std::span<WalkEdge> es, uint32_t d, Left left, std::span<uint32_t> right) {
    const int shift = std::countr_zero(d); // d is a power of two: twin / d
    make_lists(es, d, left, right);
    for (uint32_t v = 0; v < left_; ++v)
      pos_[v] = v * d;
    for (uint32_t r = 0; r < right_; ++r)
      pos_[left_ + r] = r * d;
    size_t na = 0, nb = es.size() / 2; // the first colour fills [0, n/2), the second [n/2, n)
    for (uint32_t v0 = 0; v0 < left_; ++v0) {
      for (;;) {
        uint32_t cur = v0;
        int colour = 0;
        bool moved = false;
        for (;;) {
          uint32_t p = pos_[cur];
          const uint32_t end = (cur + 1) * d;
          while (p < end && (left.twin(p) & kTaken))
            ++p;
          if (p == end) {
            pos_[cur] = p;
            break;
          }
          pos_[cur] = p + 1;
          const uint32_t twin = left.twin(p);
          const uint32_t r = left_ + (twin >> shift); // untaken: the top bit is clear
          right[twin] |= kTaken;
          es[colour ? nb++ : na++] = {r, left.id(p)};
          colour ^= 1;
          moved = true;
          uint32_t q = pos_[r];
          const uint32_t rend = (r - left_ + 1) * d;
          while (q < rend && (right[q] & kTaken))
            ++q;
          if (q == rend) {
            pos_[r] = q;
            break;
          }
          pos_[r] = q + 1;
          const uint32_t a = right[q];
          left.twin(a) |= kTaken;
          es[colour ? nb++ : na++] = {r, left.id(a)};
          colour ^= 1;
          cur = a >> shift;
        }
        if (!moved)
          break;
      }
    }
  }

  uint32_t left_, right_;
  std::vector<uint32_t> pos_;
  EdgeLists lists_;
  int shift_;
  std::stop_token stop_;
  HostTeam* team_;
};

// Every left vertex has `degree` edges (by the sinks' count), every right
// one as many, and the degree is a power of two the lists can index.
bool is_regular_bipartite(uint32_t left, uint32_t right, const std::vector<uint32_t>& sinks, uint32_t degree) {
  if (degree == 0 || !std::has_single_bit(degree) || sinks.size() != uint64_t{left} * degree ||
      sinks.size() > kTaken) // an edge's places in its ends' lists have 31 bits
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

// Fresh memory for a splitter's lists, touched first in parts a team may
// share (the splits write the lists before they read them: these zeros are
// only the kernel's page clearing, a second on one thread for a 256^3
// frame's 470 MB).
template <class T> UnfilledArray<T> touched(size_t count, HostTeam* team) {
  UnfilledArray<T> a(count);
  for_parts(team, a.size(), kHostPartLeast, [&](size_t lo, size_t hi) { std::fill(a.data() + lo, a.data() + hi, T{}); });
  return a;
}

// The Euler splits on lists of their own, freed on return: they leave
// colour c's edges at es[c * left, (c + 1) * left). The first split (of
// `degree` >= 4) runs on lists of twins alone (TwinLeft), 8 bytes an edge;
// their memory goes before the halves' lists (12 bytes an edge of a half)
// come, and the halves are coloured one after the other, each on the same
// lists (their halves, and so on, shared with a team): at most 8 bytes an
// edge of lists at any time, beside the edges' 8.
void split_in_place(uint32_t left, uint32_t right, uint32_t degree, std::span<WalkEdge> es, std::stop_token stop,
                    HostTeam* team) {
  const int shift = std::countr_zero(degree);
  uint32_t d = degree;
  if (degree >= 4) {
    {
      UnfilledArray<uint32_t> lefts = touched<uint32_t>(size_t{left} * degree, team);
      UnfilledArray<uint32_t> rights = touched<uint32_t>(size_t{right} * degree, team);
      EulerSplitter(left, right, {}, shift, stop, team)
          .split_first(es, degree, {lefts.data(), lefts.size()}, {rights.data(), rights.size()});
    }
    d = degree / 2;
  }
  UnfilledArray<HalfEdge> lefts = touched<HalfEdge>(size_t{left} * d, team);
  UnfilledArray<uint32_t> rights = touched<uint32_t>(size_t{right} * d, team);
  const EdgeLists lists{{lefts.data(), lefts.size()}, {rights.data(), rights.size()}};
  EulerSplitter splitter(left, right, lists, shift, std::move(stop), team);
  const size_t part = size_t{left} * d; // the edges of one colour class of the first split
  for (size_t at = 0; at < es.size(); at += part)
    splitter.colour(es.subspan(at, part), d);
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
  // The edges and the lists, made in parts a team may share: a 256^3
  // frame's are 470 MB of fresh memory, and the kernel's zeroing of it as
  // it is first touched took a second on one thread.
  const size_t n = sinks.size();
  UnfilledArray<WalkEdge> es(n);
  for_parts(team, n, kHostPartLeast, [&](size_t lo, size_t hi) {
    for (size_t i = lo; i < hi; ++i)
      es.data()[i] = {left + sinks[i], static_cast<uint32_t>(i)};
  });
  std::vector<uint32_t>().swap(sinks); // read: its memory goes before the lists come
  split_in_place(left, right, degree, {es.data(), es.size()}, std::move(stop), team);
  // The lists are gone; colour c's edges are es[c * left, (c + 1) * left).
  std::vector<uint32_t> colour(n);
  for_parts(team, n, kHostPartLeast, [&](size_t lo, size_t hi) {
    for (size_t k = lo; k < hi;) {
      const size_t c = k / left, end = std::min(hi, (c + 1) * left);
      for (; k < end; ++k)
        colour[es.data()[k].id] = static_cast<uint32_t>(c);
    }
  });
  return colour;
}

} // namespace pwsim
