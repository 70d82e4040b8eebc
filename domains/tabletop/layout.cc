#include "domains/tabletop/layout.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "common/check.h"
#include "common/splitmix.h"

namespace cred {

const std::array<std::string, kTabletopObjects>& TabletopObjectNames() {
  static const std::array<std::string, kTabletopObjects> names = {
      "fruit", "laptop", "phone", "glasses", "headphones", "camera", "piggy_bank"};
  return names;
}

bool IsValidLayout(const TabletopLayout& layout) {
  std::array<bool, kTabletopCells> used{};
  for (int c : layout.cell) {
    if (c < 0 || c >= kTabletopCells || used[c]) return false;
    used[c] = true;
  }
  return true;
}

void CheckLayout(const TabletopLayout& layout) {
  std::array<int, kTabletopCells> owner;
  owner.fill(-1);
  const auto& names = TabletopObjectNames();
  for (int o = 0; o < kTabletopObjects; ++o) {
    const int c = layout.cell[o];
    CRED_CHECK_ARG(c >= 0 && c < kTabletopCells,
                   names[o] << " is in cell " << c << ", outside [0, " << kTabletopCells << ")");
    CRED_CHECK_ARG(owner[c] < 0, names[o] << " and " << names[owner[c]] << " share cell " << c);
    owner[c] = o;
  }
}

TabletopLayout RandomLayout(uint64_t seed) {
  SplitMix64 rng(seed);
  std::array<int, kTabletopCells> cells;
  for (int c = 0; c < kTabletopCells; ++c) cells[c] = c;
  TabletopLayout layout;
  for (int o = 0; o < kTabletopObjects; ++o) {
    const int pick = o + rng.Below(kTabletopCells - o);
    std::swap(cells[o], cells[pick]);
    layout.cell[o] = cells[o];
  }
  return layout;
}

Eigen::VectorXd LayoutOccupancy(const TabletopLayout& layout) {
  CheckLayout(layout);
  Eigen::VectorXd occupancy = Eigen::VectorXd::Zero(kTabletopOccupancySize);
  for (int o = 0; o < kTabletopObjects; ++o) occupancy[o * kTabletopCells + layout.cell[o]] = 1.0;
  return occupancy;
}

namespace {

// Minimum-cost assignment of each of n rows to a distinct one of m ≥ n
// columns (Hungarian algorithm with potentials, O(n² m)). Returns the column
// of every row.
std::vector<int> MinCostAssignment(const Eigen::MatrixXd& cost) {
  const int n = static_cast<int>(cost.rows());
  const int m = static_cast<int>(cost.cols());
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based, column 0 is the virtual start of each augmenting path.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<int> row_of_col(m + 1, 0), way(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    row_of_col[0] = i;
    int j0 = 0;
    std::vector<double> min_to(m + 1, inf);
    std::vector<bool> used(m + 1, false);
    do {
      used[j0] = true;
      const int i0 = row_of_col[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double reduced = cost(i0 - 1, j - 1) - u[i0] - v[j];
        if (reduced < min_to[j]) {
          min_to[j] = reduced;
          way[j] = j0;
        }
        if (min_to[j] < delta) {
          delta = min_to[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[row_of_col[j]] += delta;
          v[j] -= delta;
        } else {
          min_to[j] -= delta;
        }
      }
      j0 = j1;
    } while (row_of_col[j0] != 0);
    do {
      const int j1 = way[j0];
      row_of_col[j0] = row_of_col[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(n, -1);
  for (int j = 1; j <= m; ++j) {
    if (row_of_col[j] > 0) col_of_row[row_of_col[j] - 1] = j - 1;
  }
  return col_of_row;
}

}  // namespace

TabletopLayout AssignLayout(const Eigen::VectorXd& cell_probabilities) {
  CRED_CHECK_ARG(cell_probabilities.size() == kTabletopOccupancySize,
                 "cell probabilities have " << cell_probabilities.size() << " entries, expected "
                                            << kTabletopOccupancySize << " (7 objects x 16 cells)");
  Eigen::MatrixXd cost(kTabletopObjects, kTabletopCells);
  for (int o = 0; o < kTabletopObjects; ++o) {
    for (int c = 0; c < kTabletopCells; ++c) {
      const double p = cell_probabilities[o * kTabletopCells + c];
      CRED_CHECK_ARG(std::isfinite(p) && p >= 0.0 && p <= 1.0,
                     "cell probability of " << TabletopObjectNames()[o] << " in cell " << c
                                            << " is " << p << ", outside [0, 1]");
      cost(o, c) = -std::log(std::max(p, 1e-12));
    }
  }
  const std::vector<int> assignment = MinCostAssignment(cost);
  TabletopLayout layout;
  for (int o = 0; o < kTabletopObjects; ++o) layout.cell[o] = assignment[o];
  return layout;
}

std::string LayoutToString(const TabletopLayout& layout) {
  std::ostringstream out;
  for (int o = 0; o < kTabletopObjects; ++o) {
    if (o > 0) out << ' ';
    out << TabletopObjectNames()[o] << "@(" << layout.row(o) << ',' << layout.col(o) << ')';
  }
  return out.str();
}

}  // namespace cred
