// bench-encoder: time to code one 61-frame window, and one training step, for a model shape, on
// every instruction set the encoder's kernels have here; GFLOP/s against the measured FMA peak.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "encoder_flops.h"
#include "fma_peak.h"
#include "posetree/core/process_stats.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/dtw.h"
#include "posetree/encoder/seeded_random.h"
#include "posetree/encoder/step_gradient.h"

using namespace posetree;
using namespace posetree::encoder;

int main(int argc, char** argv) {
  EncoderConfig c;
  c.hidden = argc > 1 ? std::atoi(argv[1]) : 128;
  c.decoder_width = argc > 2 ? std::atoi(argv[2]) : 256;
  const int batch = argc > 3 ? std::atoi(argv[3]) : 8;
  if (!validate_config(c).ok() || batch < 1) {
    std::fprintf(stderr, "usage: bench-encoder [HIDDEN [DECODER_WIDTH [SEGMENTS_PER_THREAD]]]\n");
    return 1;
  }
  const EncoderModel<float> model = init_model<float>(c, 1);
  SeededRandom rng(2);
  std::vector<float> poses(static_cast<std::size_t>(batch) * 220 * c.input_dim);
  for (float& v : poses) v = static_cast<float>(rng.uniform() - 0.5);
  std::vector<ClipSpan> clips;
  std::vector<Segment> segs;
  for (int b = 0; b < batch; ++b) {
    clips.push_back({b * 220LL, 220});
    segs.push_back({b * 220LL, b * 220LL + 220, b * 220LL + 30, b * 220LL + 190, b});
  }
  const StepCounts counts = count_step(segs.data(), batch, c.output_dim());
  const double peak2 = fma_peak_avx2(0.5);
  const double peak512 = fma_peak_avx512(0.5);
  std::printf(
      "hidden %d, decoder %d, %lld weights; one core's FMA peak (measured): AVX2 %.1f, "
      "AVX-512 %.1f GFLOP/s\n",
      c.hidden, c.decoder_width, static_cast<long long>(model.params.size()), peak2 * 1e-9,
      peak512 * 1e-9);
  auto share = [&](double flops_per_s) {
    char text[96];
    std::snprintf(text, sizeof text, "%.1f GFLOP/s, %.0f%% of AVX2 / %.0f%% of AVX-512 peak",
                  flops_per_s * 1e-9, peak2 > 0 ? 100 * flops_per_s / peak2 : 0.0,
                  peak512 > 0 ? 100 * flops_per_s / peak512 : 0.0);
    return std::string(text);
  };
  for (Isa isa : kAllIsas) {
    if (!isa_available(isa)) continue;
    EncodeWorkspace tape(isa);
    std::vector<float> codes(61 * c.code_dim);
    const int reps = 200;
    (void)encode_stretch(model, poses.data(), 61, codes.data(), tape);
    // Best of five rounds: the machine is shared, the least disturbed round is the cost.
    double window_s = 1e30;
    for (int round = 0; round < 5; ++round) {
      const Stopwatch window_clock;
      for (int r = 0; r < reps; ++r) {
        (void)encode_stretch(model, poses.data(), 61, codes.data(), tape);
      }
      window_s = std::min(window_s, window_clock.seconds() / reps);
    }
    // The daemon's raw-window query: only the centre frame's code, from its segment.
    const Segment centre_segment = stretch_segment(model, 61, 30).value();
    double centre_s = 1e30;
    for (int round = 0; round < 5; ++round) {
      const Stopwatch centre_clock;
      for (int r = 0; r < reps; ++r) {
        (void)encode_segment_frame(model, poses.data(), centre_segment, 30, codes.data(), tape);
      }
      centre_s = std::min(centre_s, centre_clock.seconds() / reps);
    }
    GradientWorkspace ws(isa);
    std::vector<float> grad(model.params.size());
    (void)step_gradient(model, poses.data(), clips, segs.data(), batch, counts, 1.0, grad, ws);
    double step_s = 1e30;
    for (int r = 0; r < 3; ++r) {
      const Stopwatch step_clock;
      (void)step_gradient(model, poses.data(), clips, segs.data(), batch, counts, 1.0, grad, ws);
      step_s = std::min(step_s, step_clock.seconds());
    }
    std::printf("[%s] one 61-frame window: %.3f ms (code of every frame, one thread; %s)\n",
                isa_name(isa), window_s * 1e3, share(encode_flops(c, 61) / window_s).c_str());
    std::printf("[%s] its centre frame's code alone (the daemon's query): %.3f ms (%s)\n",
                isa_name(isa), centre_s * 1e3, share(centre_flops(c, 61) / centre_s).c_str());
    std::printf("[%s] forward+backward of %d segments of 220 frames (one thread): %.3f s (%s)\n",
                isa_name(isa), batch, step_s,
                share(step_flops(c, batch, 220, batch * 160) / step_s).c_str());
  }
  // Ranking one window against 736 others (seed section 4.3): exact DTW versus code distances.
  const int others = 736;
  std::vector<float> windows(static_cast<std::size_t>(others + 1) * 61 * c.input_dim);
  for (float& v : windows) v = static_cast<float>(rng.uniform() - 0.5);
  const PoseWindow query{windows.data(), 61};
  const Stopwatch dtw_clock;
  double dtw_sum = 0;
  for (int k = 1; k <= others; ++k) {
    dtw_sum += dtw_distance(query, {windows.data() + k * 61 * c.input_dim, 61}, c.input_dim);
  }
  const double dtw_s = dtw_clock.seconds();
  std::vector<float> all_codes(static_cast<std::size_t>(others + 1) * c.code_dim);
  for (float& v : all_codes) v = static_cast<float>(rng.uniform() - 0.5);
  const Stopwatch els_clock;
  double els_sum = 0;
  for (int k = 1; k <= others; ++k) {
    double s = 0;
    for (int d = 0; d < c.code_dim; ++d) {
      const double e = all_codes[d] - all_codes[k * c.code_dim + d];
      s += e * e;
    }
    els_sum += std::sqrt(s);
  }
  const double els_s = els_clock.seconds();
  std::printf("rank one window against %d: exact DTW %.3f s, ELS %.6f s (checksums %.1f %.1f)\n",
              others, dtw_s, els_s, dtw_sum, els_sum);
  return 0;
}
