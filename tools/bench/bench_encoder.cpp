// bench-encoder: time to code one 61-frame window, and one training step, for a model shape.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "posetree/core/process_stats.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/dtw.h"
#include "posetree/encoder/seeded_random.h"
#include "posetree/encoder/segment_gradient.h"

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
  ForwardTape<float> tape;
  std::vector<float> codes(61 * c.code_dim);
  const int reps = 200;
  (void)encode_stretch(model, poses.data(), 61, codes.data(), tape);
  const Stopwatch window_clock;
  for (int r = 0; r < reps; ++r) (void)encode_stretch(model, poses.data(), 61, codes.data(), tape);
  const double window_ms = window_clock.seconds() / reps * 1e3;
  std::vector<ClipSpan> clips;
  std::vector<Segment> segs;
  for (int b = 0; b < batch; ++b) {
    clips.push_back({b * 220LL, 220});
    segs.push_back({b * 220LL, b * 220LL + 220, b * 220LL + 30, b * 220LL + 190, b});
  }
  StepWorkspace<float> ws;
  std::vector<float> grad(model.params.size());
  const StepCounts counts = count_step(segs.data(), batch, c.output_dim());
  (void)segment_gradient(model, poses.data(), clips, segs.data(), batch, counts, 1.0, grad, ws);
  const int steps = 3;
  const Stopwatch step_clock;
  for (int r = 0; r < steps; ++r) {
    (void)segment_gradient(model, poses.data(), clips, segs.data(), batch, counts, 1.0, grad, ws);
  }
  const double step_s = step_clock.seconds() / steps;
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
  std::printf("hidden %d, decoder %d, %lld weights\n", c.hidden, c.decoder_width,
              static_cast<long long>(model.params.size()));
  std::printf("one 61-frame window: %.3f ms (code of every frame, one thread)\n", window_ms);
  std::printf("forward+backward of %d segments of 220 frames (one thread): %.3f s\n", batch,
              step_s);
  std::printf("rank one window against %d: exact DTW %.3f s, ELS %.6f s (checksums %.1f %.1f)\n",
              others, dtw_s, els_s, dtw_sum, els_sum);
  return 0;
}
