// cred-train-vae: trains the tabletop layout VAE (domains/tabletop/layout_vae.h)
// on seeded random valid layouts and writes the weights file the tabletop
// domain loads, e.g.
//   nice cred-train-vae --out domains/tabletop/data/layout_vae.bin

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "common/parse_flags.h"
#include "domains/tabletop/layout_vae.h"

int main(int argc, char** argv) {
  cred::LayoutVaeTrainer::Options train;
  cred::LayoutVae::Options model;
  std::string out;
  std::string init;

  CLI::App app{
      "Trains the tabletop layout VAE (7x4x4 occupancy -> z in R^latent -> cell probabilities) on\n"
      "seeded random valid layouts with Adam, minimising binary cross-entropy + beta * KL, and\n"
      "writes its weights (float32, format in layout_vae.h). After every epoch it prints the\n"
      "training losses and, on held-out layouts (seeds disjoint from the training ones), the\n"
      "loss and the reconstruction accuracy of decoding the encoder mean: per binary cell, per\n"
      "object after the assignment to a valid layout, and per whole layout. Single-threaded."};
  app.add_option("--out", out, "Weights file to write")->required();
  app.add_option("--init", init, "Start from this weights file instead of fresh weights");
  app.add_option("--layouts", train.layouts, "Training layouts")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--held-out", train.held_out_layouts, "Held-out layouts judged after every epoch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--epochs", train.epochs, "Passes over the training layouts")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--batch", train.batch_size, "Layouts per Adam step")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--lr", train.learning_rate, "Adam step size at the start")->capture_default_str();
  app.add_option("--final-lr", train.final_learning_rate, "Step size at the end (cosine decay)")
      ->capture_default_str();
  app.add_option("--beta", train.beta_kl, "Weight of the KL term")->capture_default_str();
  app.add_option("--seed", train.seed, "Training layouts, batch order and noise (below 2^31)")
      ->capture_default_str();
  app.add_option("--init-seed", model.seed, "Initial weights (ignored with --init)")
      ->capture_default_str();
  app.add_option("--latent", model.latent_dim, "Latent dimension (ignored with --init)")
      ->capture_default_str();
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;

  try {
    cred::LayoutVae vae = init.empty() ? cred::LayoutVae(model) : cred::LayoutVae::Load(init);
    const cred::LayoutVaeTrainer trainer(train);
    std::printf("%d parameters, latent %d, %d training layouts, %d held out, batch %d, beta %g\n",
                vae.num_parameters(), vae.latent_dim(), train.layouts, train.held_out_layouts,
                train.batch_size, train.beta_kl);
    std::printf("%5s %9s %9s %9s | %9s %9s | %7s %7s %7s %7s\n", "epoch", "loss", "bce", "kl",
                "held loss", "held bce", "cell", "object", "layout", "s");
    const auto summary = trainer.Train(&vae, [](const cred::LayoutVaeTrainer::EpochReport& r) {
      std::printf("%5d %9.4f %9.4f %9.4f | %9.4f %9.4f | %7.4f %7.4f %7.4f %7.1f\n", r.epoch,
                  r.train.total, r.train.reconstruction, r.train.kl, r.held_out.total,
                  r.held_out.reconstruction, r.accuracy.cell, r.accuracy.object, r.accuracy.layout,
                  r.seconds);
      std::fflush(stdout);
    });
    vae.Save(out);
    const auto& f = summary.final;
    std::printf(
        "done: %lld steps in %.1f s; held-out loss %.4f -> %.4f (bce %.4f, kl %.4f); held-out "
        "accuracy:"
        " cell %.4f, object %.4f, layout %.4f; wrote %s\n",
        static_cast<long long>(summary.steps), f.seconds, summary.initial_held_out.total,
        f.held_out.total, f.held_out.reconstruction, f.held_out.kl, f.accuracy.cell,
        f.accuracy.object, f.accuracy.layout, out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cred-train-vae: %s\n", e.what());
    return 1;
  }
  return 0;
}
