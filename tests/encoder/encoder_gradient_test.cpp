// Every parameter block's backpropagated gradient against central finite differences (double),
// on each instruction set the kernels have here.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "encoder_test_data.h"
#include "posetree/encoder/step_gradient.h"

using namespace posetree;
using namespace posetree::encoder;

namespace {

// Each available instruction set in turn (Catch2 runs the test case once per value).
Isa each_isa() {
  const Isa isa = GENERATE(Isa::kBaseline, Isa::kAvx2, Isa::kAvx512);
  if (!isa_available(isa)) WARN(isa_name(isa) << " is not available here: checked on baseline");
  return isa;
}

struct GradFixture {
  explicit GradFixture(Isa isa) : ws(isa) {}
  EncoderConfig config = test::tiny_config();
  EncoderModel<double> model = test::jittered_model<double>(config, 11);
  // Clips of 11, 3 and 1 frames: runs of unequal length (padding), windows past clip ends.
  std::vector<ClipSpan> clips = {{0, 11}, {11, 3}, {14, 1}};
  std::vector<float> poses = test::synthetic_motion(15, 3, 5);
  std::vector<Segment> segs = cut_segments(clips, config.segment, config.context, {1, 0, 0});
  GradientWorkspace ws;

  double loss(double beta) {
    std::vector<double> grad(model.params.size(), 0.0);
    return gradient(beta, grad);
  }
  double gradient(double beta, std::vector<double>& grad) {
    const StepCounts counts =
        count_step(segs.data(), static_cast<int>(segs.size()), config.output_dim());
    return step_gradient(model, poses.data(), clips, segs.data(), static_cast<int>(segs.size()),
                         counts, beta, grad, ws)
        .total(beta);
  }
};

}  // namespace

TEST_CASE("backpropagation through time matches finite differences for every block",
          "[encoder][gradient]") {
  GradFixture fx(each_isa());
  REQUIRE(fx.segs.size() >= 4);
  const double beta = 0.7;
  std::vector<double> grad(fx.model.params.size(), 0.0);
  fx.gradient(beta, grad);
  const double eps = 1e-6;
  double worst_overall = 0;
  for (const ParamBlock& b : fx.model.layout.blocks) {
    // Every entry of small blocks, an even spread of 60 entries of the output layer.
    const std::int64_t stride = std::max<std::int64_t>(1, b.size() / 60);
    double worst = 0;
    int checked = 0;
    for (std::int64_t k = 0; k < b.size(); k += stride) {
      double& p = fx.model.params[b.offset + k];
      const double saved = p;
      p = saved + eps;
      const double up = fx.loss(beta);
      p = saved - eps;
      const double down = fx.loss(beta);
      p = saved;
      const double numeric = (up - down) / (2 * eps);
      const double analytic = grad[b.offset + k];
      // Relative error, with an absolute floor for entries near zero where central differences
      // are dominated by rounding (~1e-16 / eps).
      const double scale = std::max(std::abs(numeric) + std::abs(analytic), 1e-4);
      const double rel = std::abs(numeric - analytic) / scale;
      INFO(b.name << "[" << k << "]: analytic " << analytic << ", numeric " << numeric);
      CHECK(rel < 1e-5);
      worst = std::max(worst, rel);
      ++checked;
    }
    std::printf("gradient check [%s] %-7s %3d entries, max relative error %.2e\n",
                isa_name(fx.ws.isa()), b.name.c_str(), checked, worst);
    worst_overall = std::max(worst_overall, worst);
  }
  CHECK(worst_overall < 1e-5);
}

TEST_CASE("the gradient is not trivially zero and beta reaches the LSTM weights",
          "[encoder][gradient]") {
  GradFixture fx(each_isa());
  std::vector<double> g0(fx.model.params.size(), 0.0), g1(fx.model.params.size(), 0.0);
  const double l0 = fx.gradient(0.0, g0);
  const double l1 = fx.gradient(2.0, g1);
  CHECK(l1 > l0);
  for (const ParamBlock& b : fx.model.layout.blocks) {
    double norm = 0;
    for (std::int64_t k = 0; k < b.size(); ++k) norm += g0[b.offset + k] * g0[b.offset + k];
    INFO(b.name);
    CHECK(norm > 1e-12);
  }
  // The smoothness term depends on z only, so it moves the encoder's but not the decoder's
  // gradient.
  const ParamBlock& wh = fx.model.layout.blocks[kFwdWh];
  const ParamBlock& out = fx.model.layout.blocks[kOutW];
  CHECK(std::abs(g1[wh.offset] - g0[wh.offset]) > 1e-9);
  CHECK(g1[out.offset] == Approx(g0[out.offset]).epsilon(1e-12));
}

TEST_CASE("gradients of a split batch add up to the whole batch's", "[encoder][gradient]") {
  GradFixture fx(each_isa());
  const int n = static_cast<int>(fx.segs.size());
  const StepCounts counts = count_step(fx.segs.data(), n, fx.config.output_dim());
  std::vector<double> whole(fx.model.params.size(), 0.0), parts(fx.model.params.size(), 0.0);
  const LossValue all = step_gradient(fx.model, fx.poses.data(), fx.clips, fx.segs.data(), n,
                                      counts, 0.5, whole, fx.ws);
  GradientWorkspace ws2(fx.ws.isa());
  const LossValue a = step_gradient(fx.model, fx.poses.data(), fx.clips, fx.segs.data(), n / 2,
                                    counts, 0.5, parts, ws2);
  const LossValue b = step_gradient(fx.model, fx.poses.data(), fx.clips, fx.segs.data() + n / 2,
                                    n - n / 2, counts, 0.5, parts, ws2);
  CHECK(a.reconstruction + b.reconstruction == Approx(all.reconstruction).epsilon(1e-12));
  CHECK(a.smoothness + b.smoothness == Approx(all.smoothness).epsilon(1e-12));
  for (std::size_t k = 0; k < whole.size(); ++k) {
    INFO(k);
    REQUIRE(parts[k] == Approx(whole[k]).epsilon(1e-10).margin(1e-14));
  }
}
