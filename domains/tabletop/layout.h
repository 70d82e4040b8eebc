#pragma once
// Tabletop layouts (DESIGN.md §6): the seven objects of the paper's tabletop
// domain, each in one cell of a 4 × 4 grid on the table, no two in a cell.
// This is what the layout VAE encodes and decodes and what the MuJoCo scene
// is built from.
//
// Cells are numbered row-major, cell = row · 4 + col; row 0 is the row nearest
// the robot's base and col 0 the left-most column seen from the robot.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

namespace cred {

constexpr int kTabletopObjects = 7;
constexpr int kTabletopGridSize = 4;  // rows and columns
constexpr int kTabletopCells = kTabletopGridSize * kTabletopGridSize;
// Size of the VAE's input and output: object-major occupancy, index o · 16 + cell.
constexpr int kTabletopOccupancySize = kTabletopObjects * kTabletopCells;

enum class TabletopObject : int {
  kFruit = 0,
  kLaptop,
  kPhone,
  kGlasses,
  kHeadphones,
  kCamera,
  kPiggyBank,
};

// "fruit", "laptop", "phone", "glasses", "headphones", "camera", "piggy_bank",
// indexed by TabletopObject.
const std::array<std::string, kTabletopObjects>& TabletopObjectNames();

struct TabletopLayout {
  std::array<int, kTabletopObjects> cell{};  // per object, its cell in [0, 16)

  int row(int object) const { return cell[object] / kTabletopGridSize; }
  int col(int object) const { return cell[object] % kTabletopGridSize; }
  bool operator==(const TabletopLayout& other) const { return cell == other.cell; }
  bool operator!=(const TabletopLayout& other) const { return cell != other.cell; }
};

// Every cell in [0, 16) and no two objects in one cell.
bool IsValidLayout(const TabletopLayout& layout);
// Throws InvalidArgument naming the first object out of range or sharing a cell.
void CheckLayout(const TabletopLayout& layout);

// A layout drawn uniformly from all valid ones (16!/9! of them), reproducible
// from the seed on every platform (SplitMix64, partial Fisher–Yates).
TabletopLayout RandomLayout(uint64_t seed);

// The 7 × 4 × 4 binary occupancy, object-major (index o · 16 + cell).
Eigen::VectorXd LayoutOccupancy(const TabletopLayout& layout);

// The valid layout that best explains per-(object, cell) probabilities p
// (kTabletopOccupancySize entries, index o · 16 + cell, as the VAE decodes):
// the one-to-one assignment of objects to cells that maximises
// Σ_o log p(o, cell_o), solved exactly by the Hungarian algorithm on the
// 7 × 16 cost −log max(p, 1e-12). So decoding never yields two objects in one
// cell, and an occupancy that already is a valid layout maps to itself.
// Throws InvalidArgument on the wrong size or a value outside [0, 1] or NaN.
TabletopLayout AssignLayout(const Eigen::VectorXd& cell_probabilities);

// "fruit@(r,c) laptop@(r,c) …", for logs and test failures.
std::string LayoutToString(const TabletopLayout& layout);

}  // namespace cred
