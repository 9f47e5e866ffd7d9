// The AVX2 + FMA and AVX-512 kernels against the baseline ones: the same codes, gradients and
// training within float tolerance, and POSETREE_ISA picks the default.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "encoder_test_data.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/step_gradient.h"
#include "posetree/encoder/trainer.h"

using namespace posetree;
using namespace posetree::encoder;

namespace {

double max_abs_difference(const std::vector<float>& a, const std::vector<float>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(double(a[k]) - b[k]));
  return worst;
}

// ||a - b|| / ||a||.
double relative_difference(const std::vector<float>& a, const std::vector<float>& b) {
  double diff = 0, norm = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    diff += (double(a[k]) - b[k]) * (double(a[k]) - b[k]);
    norm += double(a[k]) * a[k];
  }
  return std::sqrt(diff / norm);
}

// One step over two clips at H 32, decoder 64, segments of 40: the gradient comparisons' case.
struct StepCase {
  EncoderModel<float> model;
  std::vector<float> poses;
  std::vector<ClipSpan> clips;
  std::vector<Segment> segs;
  int n = 0;
  StepCounts counts;
};

StepCase step_case() {
  EncoderConfig c;
  c.hidden = 32;
  c.decoder_width = 64;
  c.segment = 40;
  StepCase s;
  s.model = test::jittered_model<float>(c, 8);
  s.poses = test::synthetic_motion(300, 48, 6);
  s.clips = {{0, 180}, {180, 120}};
  s.segs = cut_segments(s.clips, c.segment, c.context);
  s.n = static_cast<int>(s.segs.size());
  s.counts = count_step(s.segs.data(), s.n, c.output_dim());
  return s;
}

}  // namespace

TEST_CASE("POSETREE_ISA picks the default instruction set", "[encoder][isa]") {
  const char* asked = std::getenv("POSETREE_ISA");
  Isa expected = Isa::kBaseline;
  for (Isa isa : kAllIsas) {
    if (isa_available(isa)) expected = isa;  // the fastest
  }
  for (Isa isa : kAllIsas) {
    if (asked != nullptr && std::strcmp(asked, isa_name(isa)) == 0 && isa_available(isa)) {
      expected = isa;
    }
  }
  CHECK(selected_isa() == expected);
  CHECK(EncodeWorkspace().isa() == selected_isa());
  CHECK(GradientWorkspace(Isa::kBaseline).isa() == Isa::kBaseline);
}

TEST_CASE("both instruction sets code a window alike", "[encoder][isa]") {
  const Isa fast_isa = GENERATE(Isa::kAvx2, Isa::kAvx512);
  if (!isa_available(fast_isa)) return;
  INFO(isa_name(fast_isa));
  EncoderConfig c;
  c.hidden = 128;
  const EncoderModel<float> model = test::jittered_model<float>(c, 5);
  const std::vector<float> poses = test::synthetic_motion(61, 48, 4);
  std::vector<float> base(61 * 128), fast(61 * 128);
  EncodeWorkspace base_ws(Isa::kBaseline), fast_ws(fast_isa);
  REQUIRE(encode_stretch(model, poses.data(), 61, base.data(), base_ws).ok());
  REQUIRE(encode_stretch(model, poses.data(), 61, fast.data(), fast_ws).ok());
  // Codes are tanh outputs (|z| < 1) after 61 recurrent steps of sums of ~200 products, rounded
  // in another order and with FMA: ~5e-7 apart here (a few float ulps of 1), far below the
  // codes' scale; 2e-5 leaves room for other data.
  const double worst = max_abs_difference(base, fast);
  WARN(isa_name(fast_isa) << ": max |z_baseline - z_fast| = " << worst);
  CHECK(worst < 2e-5);
  CHECK(base != fast);  // the fast path did run: FMA rounds differently
}

TEST_CASE("a frame's code from its segment alone is the whole stretch's, on each set",
          "[encoder][isa]") {
  EncoderConfig c;
  c.hidden = 32;
  const EncoderModel<float> model = test::jittered_model<float>(c, 3);
  const std::vector<float> poses = test::synthetic_motion(400, 48, 7);
  for (Isa isa : kAllIsas) {
    EncodeWorkspace ws(isa);
    for (int frames : {1, 2, 61, 250, 400}) {
      std::vector<float> all(static_cast<std::size_t>(frames) * 128), one(128);
      REQUIRE(encode_stretch(model, poses.data(), frames, all.data(), ws).ok());
      for (int frame : {0, frames / 2, frames - 1}) {
        INFO(isa_name(ws.isa()) << ": frame " << frame << " of " << frames);
        auto segment = stretch_segment(model, frames, frame);
        REQUIRE(segment.ok());
        REQUIRE(
            encode_segment_frame(model, poses.data(), segment.value(), frame, one.data(), ws).ok());
        // The truncated runs do the very same operations up to that frame, so where the stretch
        // is one run the code is the same bit for bit. Where it is several, they share a batch
        // and the recurrent products run B columns at a time: the baseline build gives the
        // same bits, but Eigen's FMA kernels for one column and for B add in another order.
        const bool exact = ws.isa() == Isa::kBaseline || segment.value().length() == frames;
        for (int i = 0; i < 128; ++i) {
          if (exact) {
            REQUIRE(one[i] == all[frame * 128 + i]);
          } else {
            REQUIRE(one[i] == Approx(all[frame * 128 + i]).margin(2e-5));
          }
        }
      }
    }
  }
}

TEST_CASE("both instruction sets give the same step gradient within float tolerance",
          "[encoder][isa]") {
  const Isa fast_isa = GENERATE(Isa::kAvx2, Isa::kAvx512);
  if (!isa_available(fast_isa)) return;
  INFO(isa_name(fast_isa));
  const StepCase s = step_case();
  std::vector<float> base(s.model.params.size()), fast(s.model.params.size());
  GradientWorkspace base_ws(Isa::kBaseline), fast_ws(fast_isa);
  const LossValue lb = step_gradient(s.model, s.poses.data(), s.clips, s.segs.data(), s.n, s.counts,
                                     0.5, base, base_ws);
  const LossValue lf = step_gradient(s.model, s.poses.data(), s.clips, s.segs.data(), s.n, s.counts,
                                     0.5, fast, fast_ws);
  // The loss is a float sum of ~10^5 squares, added 4 or 8 lanes at a time: ~1e-5 apart.
  CHECK(lf.reconstruction == Approx(lb.reconstruction).epsilon(1e-4));
  CHECK(lf.smoothness == Approx(lb.smoothness).epsilon(1e-4));
  // Float sums of thousands of products per entry, in another order: ~4e-7 relative here.
  const double rel = relative_difference(base, fast);
  WARN(isa_name(fast_isa) << ": ||g_baseline - g_fast|| / ||g_baseline|| = " << rel);
  CHECK(rel < 1e-5);
}

TEST_CASE("models trained on each instruction set agree within float tolerance", "[encoder][isa]") {
  const Isa fast_isa = GENERATE(Isa::kAvx2, Isa::kAvx512);
  if (!isa_available(fast_isa)) return;
  INFO(isa_name(fast_isa));
  const std::vector<float> poses = test::synthetic_motion(200, 6, 9);
  const std::vector<ClipSpan> clips = {{0, 120}, {120, 80}};
  TrainOptions o;
  o.config.input_dim = 6;
  o.config.hidden = 12;
  o.config.code_dim = 8;
  o.config.decoder_width = 24;
  o.config.context = 4;
  o.config.segment = 24;
  o.epochs = 4;
  o.batch_segments = 3;
  o.beta = 0.1;
  std::vector<double> losses[2];
  std::vector<float> params[2];
  for (int k = 0; k < 2; ++k) {
    o.isa = k == 0 ? Isa::kBaseline : fast_isa;
    auto model = train_encoder(poses.data(), 200, clips, o,
                               [&](const EpochReport& r) { losses[k].push_back(r.loss); });
    REQUIRE(model.ok());
    params[k] = model.value().params;
  }
  // Adam divides each step by the gradient's own size, so rounding differences need not shrink
  // with the gradient; over 28 steps at lr 1e-3 the weights stay ~3e-8 apart here (bound 1e-5).
  const double worst = max_abs_difference(params[0], params[1]);
  WARN(isa_name(fast_isa) << ": max |w_baseline - w_fast| = " << worst);
  CHECK(worst < 1e-5);
  CHECK(params[0] != params[1]);
  for (std::size_t e = 0; e < losses[0].size(); ++e) {
    CHECK(losses[1][e] == Approx(losses[0][e]).epsilon(1e-4));
  }
}

namespace {

// `count` floats starting `offset` floats past a 64-byte boundary inside `storage`.
float* placed(std::vector<float>& storage, std::size_t count, int offset) {
  storage.assign(count + 32, 0.0f);
  auto address = reinterpret_cast<std::uintptr_t>(storage.data());
  address = (address + 63) / 64 * 64;
  return reinterpret_cast<float*>(address) + offset;
}

// Copies of `model` until their weights have started at each 16-byte step of a 64-byte line
// (small allocations between them move the heap along).
std::vector<EncoderModel<float>> placed_copies(const EncoderModel<float>& model) {
  std::vector<EncoderModel<float>> copies;
  std::vector<std::vector<char>> spacers;
  bool seen[4] = {false, false, false, false};
  for (int tries = 0; tries < 256 && !(seen[0] && seen[1] && seen[2] && seen[3]); ++tries) {
    spacers.emplace_back(16 * (tries % 5 + 1));
    EncoderModel<float> copy = model;
    const auto line = reinterpret_cast<std::uintptr_t>(copy.params.data()) % 64 / 16;
    if (!seen[line]) copies.push_back(std::move(copy));
    seen[line] = true;
  }
  return copies;
}

}  // namespace

TEST_CASE("a step's gradient does not depend on where the buffers lie", "[encoder][isa]") {
  const StepCase s = step_case();
  const std::size_t p = s.model.params.size();
  for (Isa isa : kAllIsas) {
    if (!isa_available(isa)) continue;
    GradientWorkspace ws(isa);
    const TrainKernels& k = train_kernels(isa);
    std::vector<float> first;
    int offsets = 16;  // every gradient offset with the first copy's weights, the others at one
    for (const EncoderModel<float>& m : placed_copies(s.model)) {
      for (int offset = 0; offset < offsets; ++offset) {
        INFO(isa_name(isa) << ": weights at "
                           << reinterpret_cast<std::uintptr_t>(m.params.data()) % 64
                           << " mod 64, gradient " << offset << " floats past a line");
        std::vector<float> storage;
        float* g = placed(storage, p, offset);
        k.gradient_float(ws.state(), m, s.poses.data(), s.clips.data(), s.segs.data(), s.n,
                         s.counts, 0.5, g);
        std::vector<float> got(g, g + p);
        if (first.empty()) first = got;
        REQUIRE(std::memcmp(got.data(), first.data(), p * 4) == 0);
      }
      offsets = 1;
    }
  }
}

TEST_CASE("a window's codes do not depend on where the buffers lie", "[encoder][isa]") {
  EncoderConfig c;
  c.hidden = 32;
  const EncoderModel<float> model = test::jittered_model<float>(c, 3);
  const std::vector<float> poses = test::synthetic_motion(61, 48, 7);
  const auto segment = stretch_segment(model, 61, 30);
  REQUIRE(segment.ok());
  for (Isa isa : kAllIsas) {
    if (!isa_available(isa)) continue;
    EncodeWorkspace ws(isa);
    std::vector<float> first_all, first_one;
    for (const EncoderModel<float>& m : placed_copies(model)) {
      for (int offset = 0; offset < 16; ++offset) {
        INFO(isa_name(isa) << ": weights at "
                           << reinterpret_cast<std::uintptr_t>(m.params.data()) % 64
                           << " mod 64, codes " << offset << " floats past a line");
        std::vector<float> all_storage, one_storage;
        float* all = placed(all_storage, 61 * 128, offset);
        float* one = placed(one_storage, 128, offset);
        REQUIRE(encode_stretch(m, poses.data(), 61, all, ws).ok());
        REQUIRE(encode_segment_frame(m, poses.data(), segment.value(), 30, one, ws).ok());
        std::vector<float> got_all(all, all + 61 * 128), got_one(one, one + 128);
        if (first_all.empty()) {
          first_all = got_all;
          first_one = got_one;
        }
        REQUIRE(std::memcmp(got_all.data(), first_all.data(), got_all.size() * 4) == 0);
        REQUIRE(std::memcmp(got_one.data(), first_one.data(), got_one.size() * 4) == 0);
      }
    }
  }
}
