#pragma once
// The layers of the tabletop layout VAE (layout_vae.h), written with Eigen,
// each with its backward pass.
//
// A batch is an Eigen::MatrixXd with one column per sample. A feature map of
// C channels on an S × S grid is a column of C · S · S entries, channel-major:
// index (c · S + y) · S + x. The maps here are tiny (at most 7 × 4 × 4), so a
// convolution is applied as the dense linear map it is: its (out × in) matrix
// is assembled from the shared kernel weights once per weight change, and a
// batch then costs one matrix product. The backward pass gathers the dense
// matrix's gradient back onto the shared weights.

#include <Eigen/Core>
#include <vector>

namespace cred {

// y = A(w) x + bias, where A(w) is a linear layer, a 2-D convolution or a 2-D
// transposed convolution with weights w, and the bias is one value per output
// channel.
class AffineLayer {
 public:
  struct ConvShape {
    int in_channels = 1;
    int out_channels = 1;
    int kernel = 3;
    int stride = 1;
    int padding = 0;
    int in_size = 1;  // input maps are in_size × in_size
  };

  // Fully connected, in → out. Weights row-major [out][in].
  static AffineLayer Linear(int in, int out);
  // Convolution (cross-correlation, as in PyTorch's Conv2d):
  // out_size = ⌊(in_size + 2 · padding − kernel) / stride⌋ + 1 (padding the
  // floor leaves unused is never read). Weights [out_channel][in_channel][ky][kx].
  static AffineLayer Conv(const ConvShape& shape);
  // Transposed convolution (the adjoint of Conv, as PyTorch's ConvTranspose2d):
  // out_size = (in_size − 1) · stride − 2 · padding + kernel. Input (c, y, x)
  // adds w[c][co][ky][kx] · x to output (co, y · stride − padding + ky,
  // x · stride − padding + kx) where that lies on the output grid.
  // Weights [in_channel][out_channel][ky][kx].
  static AffineLayer ConvTranspose(const ConvShape& shape);

  int in_dim() const { return in_dim_; }
  int out_dim() const { return out_dim_; }
  int out_channels() const { return out_channels_; }
  int num_weights() const { return num_weights_; }
  // Weights then biases: the layer's slice of a parameter vector.
  int num_parameters() const { return num_weights_ + out_channels_; }
  // 1/√fan_in, fan_in the most inputs any one output sees (padding and
  // stride included): parameters are initialised uniformly in ±init_bound()
  // (PyTorch's default rule for weights and biases).
  double init_bound() const { return init_bound_; }

  // The dense out_dim × in_dim matrix A(w) and the per-output bias of the
  // parameters (weights then biases, num_parameters() entries).
  struct Dense {
    Eigen::MatrixXd matrix;
    Eigen::VectorXd bias;
  };
  Dense Assemble(const Eigen::Ref<const Eigen::VectorXd>& parameters) const;

  // y = A x + bias for every column of x.
  static Eigen::MatrixXd Forward(const Dense& dense, const Eigen::MatrixXd& x);
  // Given the forward input x and dL/dy, adds dL/d(parameters) to
  // *parameter_gradient (num_parameters() entries) and returns dL/dx.
  Eigen::MatrixXd Backward(const Dense& dense, const Eigen::MatrixXd& x, const Eigen::MatrixXd& dy,
                           Eigen::Ref<Eigen::VectorXd> parameter_gradient) const;

 private:
  // Entry (out, in) of A receives weight `weight`.
  struct Tap {
    int out, in, weight;
  };
  AffineLayer(int in_dim, int out_dim, int out_channels, int num_weights, std::vector<Tap> taps);

  int in_dim_, out_dim_, out_channels_, num_weights_;
  int out_per_channel_;  // out_dim / out_channels: the output map's cells
  double init_bound_;
  std::vector<Tap> taps_;
};

// Elementwise max(x, 0) and its backward pass (the subgradient 0 at x = 0).
Eigen::MatrixXd Relu(const Eigen::MatrixXd& x);
Eigen::MatrixXd ReluBackward(const Eigen::MatrixXd& x, const Eigen::MatrixXd& dy);

// Elementwise logistic function.
Eigen::MatrixXd Sigmoid(const Eigen::MatrixXd& logits);

// Binary cross-entropy of sigmoid(logits) against targets in [0, 1], summed
// over all entries, computed from the logits so it never takes log 0.
// With a gradient: sets *d_logits = sigmoid(logits) − targets.
double SigmoidCrossEntropy(const Eigen::MatrixXd& logits, const Eigen::MatrixXd& targets,
                           Eigen::MatrixXd* d_logits = nullptr);

// KL(N(mean, diag exp(log_variance)) ‖ N(0, I)) summed over all entries:
// −½ Σ (1 + log σ² − μ² − σ²). With gradients: dKL/dμ = μ, dKL/dlog σ² = ½(σ² − 1).
double GaussianKl(const Eigen::MatrixXd& mean, const Eigen::MatrixXd& log_variance,
                  Eigen::MatrixXd* d_mean = nullptr, Eigen::MatrixXd* d_log_variance = nullptr);

// The reparameterisation z = μ + exp(½ log σ²) ⊙ ε, and its backward pass:
// adds dL/dz to *d_mean and dL/dz ⊙ ε ⊙ ½ exp(½ log σ²) to *d_log_variance.
Eigen::MatrixXd Reparameterize(const Eigen::MatrixXd& mean, const Eigen::MatrixXd& log_variance,
                               const Eigen::MatrixXd& epsilon);
void ReparameterizeBackward(const Eigen::MatrixXd& log_variance, const Eigen::MatrixXd& epsilon,
                            const Eigen::MatrixXd& dz, Eigen::MatrixXd* d_mean,
                            Eigen::MatrixXd* d_log_variance);

}  // namespace cred
