#include "render_tree_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "posetree/core/atomic_file.h"
#include "posetree/core/pose_set.h"
#include "posetree/core/text_input.h"
#include "posetree/core/tree_layout.h"

namespace posetree {
namespace {

struct RenderArgs {
  std::string poses, newick, out;
  std::string layout = "radial";
  double figure = 40;  // pixels per stick figure
};

std::string number(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.1f", v);
  return s;
}

// A front view (x right, y up) of one pose, `size` pixels tall, centred at (cx, cy).
std::string stick_figure(const float* p, double cx, double cy, double size) {
  const double scale = size / 1.8;  // the standard skeleton stands about 1.7 m
  const double mid_y = 0.5 * (p[3 * kHead + 1] + std::min(p[3 * kLAnkle + 1], p[3 * kRAnkle + 1]));
  const auto x = [&](int j) { return cx + scale * p[3 * j]; };
  const auto y = [&](int j) { return cy - scale * (p[3 * j + 1] - mid_y); };
  std::string svg;
  for (int j = 1; j < kJointCount; ++j) {
    const int q = kJointParent[j];
    const bool left = (j >= kLShoulder && j <= kLWrist) || (j >= kLHip && j <= kLAnkle);
    const bool right = (j >= kRShoulder && j <= kRWrist) || (j >= kRHip && j <= kRAnkle);
    const char* colour = left ? "#1f5fbf" : right ? "#c0392b" : "#333";
    svg += "<line x1=\"" + number(x(q)) + "\" y1=\"" + number(y(q)) + "\" x2=\"" + number(x(j)) +
           "\" y2=\"" + number(y(j)) + "\" stroke=\"" + colour + "\"/>";
  }
  svg += "<circle cx=\"" + number(x(kHead)) + "\" cy=\"" + number(y(kHead)) + "\" r=\"" +
         number(0.06 * size) + "\" fill=\"#333\"/>";
  return svg;
}

int run(const RenderArgs& a) {
  const auto fail = [](const std::string& m) {
    return std::fprintf(stderr, "error: %s\n", m.c_str()), 1;
  };
  if (a.layout != "radial" && a.layout != "equal-angle")
    return fail("--layout must be radial or equal-angle");
  if (!(a.figure >= 8 && a.figure <= 400)) return fail("--figure must be 8..400 pixels");
  Result<std::vector<float>> poses = read_poses_npy(a.poses);
  if (!poses) return fail(poses.error().message);
  Result<std::string> text = read_text_file(a.newick, std::size_t{1} << 28);
  if (!text) return fail(text.error().message);
  Result<LabelledTree> parsed = parse_newick(text.value(), a.newick);
  if (!parsed) return fail(parsed.error().message);
  const UnrootedTree& tree = parsed.value().tree;
  const std::vector<std::int64_t>& labels = parsed.value().labels;
  const auto frames = static_cast<std::int64_t>(poses.value().size() / kPoseFloats);
  for (std::int64_t f : labels) {
    if (f >= frames)
      return fail(a.newick + ": leaf " + std::to_string(f) + " is not a frame of " + a.poses);
  }
  const int n = tree.leaf_count;
  std::vector<Point2> pos =
      a.layout == "radial" ? radial_leaf_layout(tree) : equal_angle_layout(tree);
  // Scale so that neighbouring leaves sit a figure and a gap apart.
  double scale = std::max(200.0, n * a.figure * 1.15 / (2 * 3.14159265358979));
  if (a.layout == "equal-angle") {
    double nearest = 1e300;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j)
        nearest = std::min(nearest, std::hypot(pos[i].x - pos[j].x, pos[i].y - pos[j].y));
    }
    scale = std::clamp(a.figure * 1.1 / std::max(nearest, 1e-9), 20.0, 400.0);
  }
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  for (const Point2& p : pos) {
    lo_x = std::min(lo_x, p.x * scale), hi_x = std::max(hi_x, p.x * scale);
    lo_y = std::min(lo_y, p.y * scale), hi_y = std::max(hi_y, p.y * scale);
  }
  const double margin = 1.6 * a.figure;
  const double width = hi_x - lo_x + 2 * margin, height = hi_y - lo_y + 2 * margin;
  const auto sx = [&](double v) { return v * scale - lo_x + margin; };
  const auto sy = [&](double v) { return v * scale - lo_y + margin; };
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + number(width) +
                    "\" height=\"" + number(height) + "\" viewBox=\"0 0 " + number(width) + " " +
                    number(height) + "\">\n";
  svg +=
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<g stroke=\"#999\" "
      "stroke-width=\"1\">";
  for (const auto& [u, v] : tree.edges) {
    svg += "<line x1=\"" + number(sx(pos[u].x)) + "\" y1=\"" + number(sy(pos[u].y)) + "\" x2=\"" +
           number(sx(pos[v].x)) + "\" y2=\"" + number(sy(pos[v].y)) + "\"/>";
  }
  svg += "</g>\n<g stroke-width=\"" + number(std::max(1.0, a.figure / 20)) +
         "\" stroke-linecap=\"round\">\n";
  for (int leaf = 0; leaf < n; ++leaf) {
    // Figures sit just outside their leaf, away from the centre.
    const double r = std::hypot(pos[leaf].x, pos[leaf].y);
    const double ox = r > 0 ? pos[leaf].x / r : 0, oy = r > 0 ? pos[leaf].y / r : 0;
    const double cx = sx(pos[leaf].x) + ox * 0.7 * a.figure,
                 cy = sy(pos[leaf].y) + oy * 0.7 * a.figure;
    svg += "<g><title>frame " + std::to_string(labels[leaf]) + "</title>" +
           stick_figure(&poses.value()[labels[leaf] * kPoseFloats], cx, cy, a.figure) + "</g>\n";
  }
  svg += "</g>\n</svg>\n";
  if (Status s = write_file_atomically(a.out, svg); !s) return fail(s.error().message);
  std::printf("wrote %s: %d leaves, %.0f x %.0f px\n", a.out.c_str(), n, width, height);
  return 0;
}

}  // namespace

void add_render_tree_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd =
      app.add_subcommand("render-tree", "Draw a tree as SVG with the exemplar poses at its leaves");
  cmd->add_option("--poses", args->poses, "Poses (N x 16 x 3 float32 .npy)")->required();
  cmd->add_option("--newick", args->newick, "The tree (leaves: frame indices)")->required();
  cmd->add_option("--out", args->out, "SVG file to write")->required();
  cmd->add_option("--layout", args->layout, "radial (leaves on a circle) or equal-angle")
      ->capture_default_str();
  cmd->add_option("--figure", args->figure, "Stick figure height in pixels")->capture_default_str();
  cmd->callback([args, &exit_code]() { exit_code = run(*args); });
}

}  // namespace posetree
