// The nearest of a list of known names, for the one-line errors that name
// an unknown setting, choice or platform parameter ("did you mean ...?").
// Header only, no SimGrid.
#pragma once

#include <algorithm>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

namespace pwsim {

// Levenshtein distance: insertions, deletions and substitutions of one character.
inline size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), size_t{0});
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// "; did you mean 'NAME'?" for the known name nearest `name`, when it is
// within 3 edits (or a third of the name's length, whichever is larger);
// "" otherwise.
template <class Names>
std::string did_you_mean(std::string_view name, const Names& known) {
  size_t best = SIZE_MAX;
  std::string_view nearest;
  for (const auto& k : known) {
    const std::string_view kv(k);
    if (const size_t e = edit_distance(name, kv); e < best) {
      best = e;
      nearest = kv;
    }
  }
  const size_t limit = std::max<size_t>(3, name.size() / 3);
  return best <= limit && best > 0 ? "; did you mean '" + std::string(nearest) + "'?" : std::string();
}

} // namespace pwsim
