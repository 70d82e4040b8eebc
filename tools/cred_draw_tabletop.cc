// cred-draw-tabletop: the tabletop environment of a θ with up to two CHOMP
// trajectories A and B, as a top-down SVG and (where EGL works) the MuJoCo
// picture a person would be shown, e.g.
//   cred-draw-tabletop --user-study --wb 0,0,0,-1 --svg table.svg --png table.png

#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "common/parse_flags.h"
#include "tools/vector_text.h"
#include "domains/tabletop/tabletop_domain.h"
#include "domains/tabletop/tabletop_picture.h"

namespace {

using cred::tools::Format;
using cred::tools::ToVector;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Draws a tabletop environment (the layout the VAE decodes from theta) with up to two CHOMP\n"
      "trajectories A and B: a top-down SVG (--svg) and the MuJoCo offscreen picture (--png, needs\n"
      "EGL). Weights are comma-separated over the features [fruit, accessories, electronics, length]."};
  std::vector<double> theta, wa, wb;
  bool user_study = false;
  std::string svg_path, png_path, vae = cred::DefaultLayoutVaePath();
  int width = 800, height = 600;
  app.add_option("--theta", theta, "latent z in [-3,3]^20; default: the domain's default theta")->delimiter(',');
  app.add_option("--vae", vae, "layout VAE weights file")->capture_default_str();
  auto* wa_option = app.add_option("--wa", wa, "weights of trajectory A")->delimiter(',');
  app.add_flag("--user-study", user_study, "trajectory A uses the user-study ground truth w ~ [-0.1, -0.1, -2, -1]")
      ->excludes(wa_option);
  app.add_option("--wb", wb, "weights of trajectory B (needs A: --wa or --user-study)")->delimiter(',');
  app.add_option("--svg", svg_path, "top-down SVG to write");
  app.add_option("--png", png_path, "MuJoCo picture (PNG) to write");
  app.add_option("--width", width, "PNG width, pixels")->capture_default_str()->check(CLI::Range(16, 8192));
  app.add_option("--height", height, "PNG height, pixels")->capture_default_str()->check(CLI::Range(16, 8192));
  if (const int status = cred::ParseFlags(app, argc, argv); status >= 0) return status;

  try {
    CRED_CHECK_ARG(!svg_path.empty() || !png_path.empty(), "nothing to write: give --svg and/or --png");
    CRED_CHECK_ARG(wb.empty() || !wa.empty() || user_study, "--wb needs trajectory A: give --wa or --user-study");
    cred::TabletopDomain::Options options;
    options.vae_path = vae;
    const cred::TabletopDomain domain(options);
    const Eigen::VectorXd z = theta.empty() ? domain.default_theta() : ToVector(theta);
    const auto env = domain.MakeEnvironment(z);
    std::vector<Eigen::VectorXd> weights;
    if (user_study) weights.push_back(domain.user_study_weights());
    else if (!wa.empty()) weights.push_back(ToVector(wa));
    if (!wb.empty()) weights.push_back(ToVector(wb));
    std::vector<cred::Trajectory> trajectories;
    for (const Eigen::VectorXd& w : weights) trajectories.push_back(domain.Plan(*env, w));
    std::vector<const cred::Trajectory*> drawn;
    for (const cred::Trajectory& t : trajectories) drawn.push_back(&t);

    std::cout << "layout: " << cred::LayoutToString(domain.LayoutOf(*env)) << "\n";
    for (size_t i = 0; i < trajectories.size(); ++i) {
      const cred::Trajectory& t = trajectories[i];
      std::cout << (i == 0 ? "A" : "B") << ": w " << Format(weights[i])
                << " -> features [fruit,accessories,electronics,length] = " << Format(t.features)
                << (t.reached_goal ? "" : " (" + t.note + ")") << "\n";
    }
    if (!svg_path.empty()) {
      std::ofstream out(svg_path, std::ios::binary);
      out << domain.DrawSvg(*env, drawn);
      out.close();
      CRED_CHECK_ARG(out.good(), "cannot write '" << svg_path << "'");
      std::cout << "wrote " << svg_path << "\n";
    }
    if (!png_path.empty()) {
      cred::TabletopPictureOptions picture;
      picture.camera.width = width;
      picture.camera.height = height;
      cred::WritePng(cred::RenderTabletopPicture(domain.SceneOf(*env), drawn, picture), png_path);
      std::cout << "wrote " << png_path << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "cred-draw-tabletop: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
