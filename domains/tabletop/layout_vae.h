#pragma once
// The tabletop layout VAE (DESIGN.md §6): the environment parameter θ of the
// tabletop domain is a latent vector z ∈ ℝ²⁰, and the table's layout is what
// the decoder makes of z.
//
// Network (shapes per sample; maps are channel × row × column, the 7 × 4 × 4
// input being the object-major occupancy of layout.h, index o · 16 + cell):
//   encoder  7×4×4 → conv 3×3 stride 2 pad 1, ReLU → 32×2×2
//                  → conv 3×3 stride 2 pad 1, ReLU → 64×1×1
//                  → linear 64 → 20 (mean μ) and linear 64 → 20 (log σ²)
//   decoder  z ∈ ℝ²⁰ → linear 20 → 64, ReLU → 64×1×1
//                  → transposed conv 4×4 stride 2 pad 1, ReLU → 32×2×2
//                  → transposed conv 4×4 stride 2 pad 1 → 7×4×4 → sigmoid
// Padding 1 makes the sizes work: ⌊(4 + 2 − 3)/2⌋ + 1 = 2, ⌊(2 + 2 − 3)/2⌋ + 1 = 1,
// (1 − 1)·2 − 2 + 4 = 2, (2 − 1)·2 − 2 + 4 = 4. On these tiny maps padding
// means some kernel taps only ever see zeros (the second convolution uses 2×2
// of its 3×3 taps, the first transposed convolution the central 2×2 of its
// 4×4); they are kept so the architecture is the one the paper describes.
// The layers and their backward passes are in vae_layers.h.
//
// Loss per layout (the negative ELBO, β-weighted): the binary cross-entropy of
// the 112 decoded cell probabilities against the occupancy, plus
// β · KL(q(z | x) ‖ N(0, I)), with z = μ + σ ⊙ ε (one ε per layout and step).
// β ≪ 1 (default 0.01, LayoutVaeTrainer::Options) buys the exact
// reconstruction the domain needs: a layout carries log₂(16!/9!) ≈ 25.8 bits,
// which β = 1 prices at parity with the reconstruction gain, so the KL term
// squeezes layouts together. Measured (100k layouts, 10 epochs): β = 0.1 puts
// 80 % of held-out objects back in their cell, β = 0.01 97.5 %. The price is
// a posterior further from N(0, I) (KL ≈ 70 nats); the decoder still maps
// prior samples and box corners to valid and varied layouts (the tests check).
// Optimiser Adam, step size decayed by a cosine.
//
// Decoding to a layout: Decode(z) gives independent per-(object, cell)
// probabilities; DecodeLayout(z) = AssignLayout(Decode(z)), the one-to-one
// object → cell assignment maximising Σ_o log p(o, cell_o) (Hungarian,
// layout.h). So every z — however far from the prior — decodes to a valid
// layout: each object in one cell, no two objects in a cell.
//
// Weights file (little-endian):
//   bytes 0–7    magic "CREDLVAE"
//   bytes 8–11   uint32 format version (1)
//   bytes 12–15  uint32 latent dimension
//   bytes 16–19  uint32 parameter count P (must match the latent dimension)
//   then P float32 parameters, layer by layer in the order conv1, conv2, mean
//   head, log-variance head, decoder linear, transposed conv 1, transposed
//   conv 2; per layer its weights (layouts in vae_layers.h, as PyTorch's) then
//   its per-channel biases. Nothing follows.
// Parameters live as double in memory and are stored as float32, so a loaded
// model saves back to the same bytes.
//
// The committed file, domains/tabletop/data/layout_vae.bin (243,536 bytes), was
// trained with the defaults:
//   nice cred-train-vae --out domains/tabletop/data/layout_vae.bin
// (2·10⁵ layouts, 25 epochs, batch 64, Adam 3e-3 → 1e-4, β = 0.01, seed 0,
// init seed 0; 78,125 steps, 471 s wall on one shared core). Final figures:
// training loss 0.882 (BCE 0.257, KL 62.5); on the 1000 held-out layouts
// loss 0.889 (BCE 0.263, KL 62.6) and reconstruction from the encoder mean
// cell 0.9995, object 0.9999, layout 0.9990. Training is deterministic given
// its seeds, the compiler and its flags (floating-point order may differ
// between builds).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "domains/tabletop/layout.h"
#include "domains/tabletop/vae_layers.h"

namespace cred {

class LayoutVae {
 public:
  struct Options {
    int latent_dim = 20;
    // Initial weights and biases are uniform in ±1/√fan_in per layer
    // (AffineLayer::init_bound), drawn from SplitMix64(seed) in file order.
    uint64_t seed = 0;
  };

  explicit LayoutVae(const Options& options);

  // Throws InvalidArgument naming the path and what is wrong: missing or
  // unreadable, truncated, wrong magic, unsupported version, parameter count
  // not matching the latent dimension, trailing bytes, a non-finite value.
  static LayoutVae Load(const std::string& path);
  // Throws InvalidArgument naming the path if it cannot be written.
  void Save(const std::string& path) const;

  int latent_dim() const { return latent_dim_; }

  struct Encoding {
    Eigen::VectorXd mean, log_variance;  // latent_dim() entries each
  };
  // q(z | occupancy). occupancy: kTabletopOccupancySize finite entries
  // (normally 0/1 from LayoutOccupancy).
  Encoding Encode(const Eigen::VectorXd& occupancy) const;
  // p(o, cell) for every object and cell (kTabletopOccupancySize entries,
  // index o · 16 + cell) from z (latent_dim() finite entries). Entries are in
  // (0, 1) up to double rounding: a logit above ~37 rounds to exactly 1.
  Eigen::VectorXd Decode(const Eigen::VectorXd& z) const;
  // AssignLayout(Decode(z)): always a valid layout.
  TabletopLayout DecodeLayout(const Eigen::VectorXd& z) const;
  // Every method above is const and touches no shared mutable state, so
  // planner workers may call them concurrently.

  // --- Training (LayoutVaeTrainer uses these; so do the gradient tests) ---

  int num_parameters() const { return static_cast<int>(parameters_.size()); }
  // All parameters in file order.
  const Eigen::VectorXd& parameters() const { return parameters_; }
  // Throws InvalidArgument on the wrong size or a non-finite value.
  void SetParameters(const Eigen::VectorXd& parameters);

  struct Loss {
    // Means per layout over the batch.
    double reconstruction = 0.0;  // binary cross-entropy, nats, summed over 112 cells
    double kl = 0.0;              // KL(q(z | x) ‖ N(0, I)), nats
    double total = 0.0;           // reconstruction + β · kl
  };
  // The loss of a batch: occupancies kTabletopOccupancySize × B, epsilon
  // latent_dim() × B (the reparameterisation noise, one column per layout),
  // β ≥ 0. If gradient is given, sets it to d(total)/d(parameters).
  Loss Evaluate(const Eigen::MatrixXd& occupancies, const Eigen::MatrixXd& epsilon, double beta_kl,
                Eigen::VectorXd* gradient = nullptr) const;

 private:
  explicit LayoutVae(int latent_dim);  // zero parameters, dense_ not assembled

  int latent_dim_;
  std::vector<AffineLayer> layers_;  // file order
  std::vector<int> offsets_;         // each layer's first parameter
  Eigen::VectorXd parameters_;
  std::vector<AffineLayer::Dense> dense_;  // assembled from parameters_
};

// The committed trained file: std::string(CRED_TABLETOP_DATA_DIR) + "/layout_vae.bin".
std::string DefaultLayoutVaePath();

// Layouts the VAE is trained on and judged on. Training layout i of a run
// with seed s is RandomLayout(s · 2³² + i) (s < 2³¹, i < 2³²); held-out
// layout j is RandomLayout(2⁶³ + j). The seeds never meet, so held-out
// layouts are unseen up to chance repeats (the default training set of
// 2·10⁵ layouts covers 0.35 % of the 16!/9! ≈ 5.8·10⁷ valid ones).
uint64_t TrainingLayoutSeed(uint64_t seed, int64_t index);
uint64_t HeldOutLayoutSeed(int64_t index);
std::vector<TabletopLayout> HeldOutLayouts(int count);

// How well decoding the encoder mean reconstructs layouts.
struct LayoutVaeAccuracy {
  double cell = 0.0;    // of the 112 binary cells, fraction with (Decode(μ) > ½) = occupancy
  double object = 0.0;  // of the objects, fraction DecodeLayout(μ) puts in their own cell
  double layout = 0.0;  // of the layouts, fraction DecodeLayout(μ) reproduces exactly
};
LayoutVaeAccuracy ReconstructionAccuracy(const LayoutVae& vae,
                                         const std::vector<TabletopLayout>& layouts);

// Trains a LayoutVae on seeded random valid layouts with Adam.
class LayoutVaeTrainer {
 public:
  struct Options {
    int layouts = 200000;         // training layouts (TrainingLayoutSeed(seed, i))
    int held_out_layouts = 1000;  // judged after every epoch (HeldOutLayouts)
    int epochs = 25;
    int batch_size = 64;
    double learning_rate = 3e-3;        // Adam step size at the start …
    double final_learning_rate = 1e-4;  // … decayed by a cosine to this at the end
    double beta_kl = 0.01;              // β, the weight of the KL term (see the top)
    // Layout set, batch order and reparameterisation noise. The initial
    // weights are the model's own (LayoutVae::Options::seed).
    uint64_t seed = 0;
  };

  struct EpochReport {
    int epoch = 0;               // 1-based
    LayoutVae::Loss train;       // mean over the epoch's batches
    LayoutVae::Loss held_out;    // on the held-out layouts, fixed noise
    LayoutVaeAccuracy accuracy;  // held-out reconstruction
    double seconds = 0.0;        // since training started
  };

  struct Summary {
    LayoutVae::Loss initial_held_out;  // before the first step
    EpochReport final;                 // after the last epoch
    int64_t steps = 0;
  };

  explicit LayoutVaeTrainer(const Options& options);

  // Trains *vae in place (from its current weights); calls progress after
  // every epoch if given.
  Summary Train(LayoutVae* vae, const std::function<void(const EpochReport&)>& progress = {}) const;

 private:
  Options options_;
};

}  // namespace cred
