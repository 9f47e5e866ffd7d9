#include "encoder_stage.h"

#include "posetree/encoder/model_file.h"
#include "posetree/encoder/presets.h"
#include "posetree/encoder/trainer.h"
#include "stage_cache.h"

namespace posetree::build_detail {

Result<encoder::EncoderModel<float>> encoder_stage(const PoseSet& set, const BuildOptions& a,
                                                   const std::string& dir,
                                                   std::map<std::string, std::string>& cache_log) {
  if (!a.model.empty()) {
    cache_log["encoder"] = "given";
    return encoder::read_model(a.model);
  }
  encoder::TrainOptions o = encoder_preset(a.preset);
  if (a.epochs > 0) o.epochs = a.epochs;
  if (a.hidden > 0) o.config.hidden = a.hidden;
  o.seed = a.seed;
  o.augmentation = a.augmentation;
  const std::vector<encoder::ClipSpan> spans = clip_spans(set.clips);
  if (apply_training_budget(spans, a.preset, a.budget_segments, a.epochs > 0, o))
    say(a, "  encoder: %lld segment-steps drawn across the library (epochs would take %lld)\n",
        static_cast<long long>(o.budget_segments),
        static_cast<long long>(encoder::segments_per_epoch(spans, o) * o.epochs));
  std::string clips;
  for (const ClipRecord& c : set.clips)
    clips += std::to_string(c.first_frame) + "+" + std::to_string(c.frame_count) + ";";
  // Epoch-trained keys stay as they were, so earlier caches still hit.
  const std::string budget =
      o.budget_segments > 0 ? " b" + std::to_string(o.budget_segments) : std::string();
  // Likewise rig noise: in the key only when on.
  const std::string noise = o.augmentation.enabled()
                                ? " r" + std::to_string(o.augmentation.rest_degrees) + " l" +
                                      std::to_string(o.augmentation.bone_length)
                                : std::string();
  const std::string parameters = clips + a.preset + " e" + std::to_string(o.epochs) + budget +
                                 " h" + std::to_string(o.config.hidden) + " s" +
                                 std::to_string(o.seed) + noise;
  const std::string path =
      dir + "/encoder-" + key(parameters, set.poses.data(), set.poses.size() * 4) + ".bin";
  if (Result<encoder::EncoderModel<float>> hit = encoder::read_model(path);
      hit && build_detail::cache_entry_intact(path)) {
    cache_log["encoder"] = "cached";
    return hit;
  }
  Result<encoder::EncoderModel<float>> model = encoder::train_encoder(
      set.poses.data(), set.frame_count(), spans, o, [&a](const encoder::EpochReport& r) {
        if (r.epoch == 1 || r.epoch == r.epochs || r.epoch % 10 == 0) {
          say(a, "  epoch %d/%d: loss %.5f, %.2f s\n", r.epoch, r.epochs, r.loss, r.seconds);
        }
      });
  if (!model) return model;
  if (Status s = encoder::write_model(path, model.value()); !s) return s.error();
  if (Status s = build_detail::seal_cache_entry(path); !s) return s.error();
  cache_log["encoder"] = "trained";
  return model;
}

}  // namespace posetree::build_detail
